"""`robmot track --tracker robmot-code` writes the rows the authors' C++ writes.

data/kitti/reference/authors-cpp/<det>/ is what the authors' own C++ (MohamedNagyMostafa/RobMOT,
snapshot c30744c) wrote on the vendored detections with identity ego poses and the vendored
calibration (data/kitti/README.md). For every detector, robmot-code must write every one of
its rows (same frame, same camera-frame centre within 2e-3 m, the same 2D box to the pixel),
no other row, with track ids that map one to one per sequence (sim.kitti.rows). The comparison
itself must fail on a deliberately broken output, so that a pass means something.
"""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from sim.cli import main
from sim.io import kitti
from sim.kitti.rows import compare_folders

DATA = Path(__file__).parents[3] / "data" / "kitti"
DETECTORS = ("casa", "pointrcnn", "pvrcnn", "second")


@pytest.fixture(scope="module")
def tracked(tmp_path_factory):
    """robmot-code's output folder per detector (tracked once for the module)."""
    root = tmp_path_factory.mktemp("authors-cpp")
    out = {}
    for det in DETECTORS:
        out[det] = root / det
        assert main(["track", str(DATA / "detections" / det), str(out[det]), "--preset", det,
                     "--tracker", "robmot-code", "--calib", str(DATA / "calib")]) == 0
    return out


@pytest.mark.parametrize("det", DETECTORS)
def test_robmot_code_writes_every_row_of_the_authors_cpp(tracked, det):
    result = compare_folders(tracked[det], DATA / "reference" / "authors-cpp" / det)
    t = result.total
    assert t.reference > 26_000 and len(result.sequences) >= 20
    assert (t.missing, t.extra, t.conflicts) == (0, 0, 0), result.table()
    assert t.boxes_differ == 0, result.table()      # the C++'s 2D boxes, to the pixel
    assert result.identical


def _write(path, seq, keep=None, track_id=None, xyz=None):
    keep = np.ones(len(seq), bool) if keep is None else keep
    tid = seq.track_id if track_id is None else track_id
    xyz = seq.xyz_cam if xyz is None else xyz
    lines = [f"{f} {i} Car -1 -1 -10 {b[0]:g} {b[1]:g} {b[2]:g} {b[3]:g} 0 0 -1 "
             f"{p[0]:.4f} {p[1]:.4f} {p[2]:.4f} -10 {s:g}\n"
             for f, i, b, p, s in zip(seq.frame[keep], tid[keep], seq.bbox2d[keep], xyz[keep],
                                      seq.score[keep], strict=False)]
    path.write_text("".join(lines))


def test_the_comparison_catches_a_broken_output(tracked, tmp_path):
    """One sequence of robmot-code's SECOND output, broken four ways: each is caught."""
    ref_dir = DATA / "reference" / "authors-cpp" / "second"
    seq = kitti.read_sequence(tracked["second"] / "0001.txt", check_sizes=False)
    ids, counts = np.unique(seq.track_id, return_counts=True)
    a, b = ids[np.argsort(counts)[-2:]]                   # the two longest tracks
    frames = np.unique(seq.frame[seq.track_id == a])
    mid = frames[frames.size // 2]

    ref = tmp_path / "ref"
    ref.mkdir()
    shutil.copy(ref_dir / "0001.txt.gz", ref / "0001.txt.gz")
    n = iter(range(100))

    def compare(**change):
        d = tmp_path / f"broken-{next(n)}"
        d.mkdir()
        _write(d / "0001.txt", seq, **change)
        return compare_folders(d, ref).total

    ok = compare()
    assert ok.identical and ok.reference == len(seq)
    drop = np.ones(len(seq), bool)
    drop[len(seq) // 2] = False
    assert compare(keep=drop).missing == 1
    swapped = seq.track_id.copy()
    late = seq.frame >= mid
    swapped[late & (seq.track_id == a)] = b
    swapped[late & (seq.track_id == b)] = a
    s = compare(track_id=swapped)
    assert s.conflicts > 0 and s.missing == 0 and not s.identical
    moved = seq.xyz_cam.copy()
    moved[7, 0] += 0.01
    m = compare(xyz=moved)
    assert (m.missing, m.extra) == (1, 1)
    merged = seq.track_id.copy()
    merged[merged == b] = a                                # two C++ tracks as one of ours
    assert compare(track_id=merged).conflicts > 0
