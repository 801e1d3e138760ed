"""Round two of the fault suite (issue 26), under CPU load: the new one-line errors keep exit
code 2 and one stderr line when the machine is busy, as the first round's do
(test_faults.py::test_error_exit_codes_stay_2_under_cpu_load)."""
from __future__ import annotations

import gzip
import zlib
from pathlib import Path

import pytest
from test_faults import CASA, REPO, _run_cli, cpu_load

CALIB = REPO / "data" / "kitti" / "calib"


def _cases(root: Path) -> dict[str, list[str]]:
    """name -> argv that must exit 2 with one line (cases 9, 22, 24, 25, 13 of issue 26)."""
    lines = gzip.decompress((CASA / "0000.txt.gz").read_bytes()).splitlines()[:400]
    det = root / "det"
    det.mkdir()
    (det / "0000.txt").write_bytes(b"\n".join(lines) + b"\n")
    bad = root / "latin1"
    bad.mkdir()
    (bad / "0000.txt").write_bytes(
        b"0 C\xe4r -1 -1 -10 100 100 200 200 1.5 1.6 3.9 0 1.7 10 0 9\n"
    )
    bomb = root / "bomb"
    bomb.mkdir()
    c = zlib.compressobj(1, zlib.DEFLATED, 16 + zlib.MAX_WBITS)
    (bomb / "0000.txt.gz").write_bytes(b"".join([c.compress(b"\0" * (1 << 20))
                                                 for _ in range(300)] + [c.flush()]))
    calib = root / "calib"
    calib.mkdir()
    text = (CALIB / "0000.txt").read_text().splitlines()
    (calib / "0000.txt").write_text("\n".join(
        "P2: " + " ".join(["0"] * 12) if ln.startswith("P2") else ln for ln in text) + "\n")
    return {
        "non_utf8": ["track", str(bad), str(root / "o1"), "--preset", "casa"],
        "gzip_bomb": ["track", str(bomb), str(root / "o2"), "--preset", "casa"],
        "zero_p2": ["track", str(det), str(root / "o3"), "--preset", "casa",
                    "--tracker", "robmot-code", "--calib", str(calib)],
        "nan_min_score": ["calibrate", "--truth", str(REPO / "data/kitti/label_02"),
                          "--detections", str(det), "--min-score", "nan"],
        "bad_range": ["tune", "--detections", str(det), "--preset", "casa", "--range",
                      "sigma=-5:-1", "--out", str(root / "t.yaml")],
    }


@pytest.mark.slow
def test_round_two_error_exit_codes_stay_2_with_one_line_under_cpu_load(tmp_path):
    cases = _cases(tmp_path)
    seen: dict[str, list[tuple[int, int]]] = {name: [] for name in cases}
    with cpu_load(3):
        for _ in range(3):
            for name, argv in cases.items():
                p = _run_cli(argv)
                seen[name].append((p.returncode, len(p.stderr.strip().splitlines())))
    assert all(set(v) == {(2, 1)} for v in seen.values()), seen
    assert not any((tmp_path / o).exists() for o in ("o1", "o2", "o3", "t.yaml"))
