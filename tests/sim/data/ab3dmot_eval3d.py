"""Make tests/sim/data/ab3dmot_eval3d.json: AB3DMOT's own KITTI 3D MOT evaluation run on the
vendored outputs, the reference sim.kitti.eval3d is tested against
(tests/sim/kitti/test_eval3d.py).

Test-only tooling: nothing in the product imports AB3DMOT or this file. Needs a copy of AB3DMOT's
repository (git directory; github xinshuoweng/AB3DMOT) and a Python with numpy, scipy, numba
and matplotlib (AB3DMOT's evaluate.py imports them; the repository's venv has them):

  python tests/sim/data/ab3dmot_eval3d.py AB3DMOT_GIT_DIR WORK_DIR [--parse-only]

For each case it builds WORK_DIR/<harness>/ = AB3DMOT's scripts/KITTI/ and the four
AB3DMOT_libs files the evaluation imports (git archive of the commit), its labels
(scripts/KITTI/label/, byte for byte data/kitti/label_02), results/KITTI/<case>/data_0/NNNN.txt
(the tracks, decompressed), a one-line module xinshuo_io (AB3DMOT_libs/kitti_oxts imports its
`fileparts`; the evaluation never calls it), and, for CasA (no detections of 0019), the val
seqmap without 0019. Then, from WORK_DIR/<harness>/, exactly AB3DMOT's documented command
(docs/KITTI.md):

  NUMBA_DISABLE_JIT=1 PYTHONPATH=. python scripts/KITTI/evaluate.py <case> 1 3D <threshold>

(NUMBA_DISABLE_JIT: its @jit roty does not compile on numba >= 0.5x; plain Python gives the same
numbers.) The printed figures (4 decimals) go into the JSON, with AB3DMOT's per-pass sweep
lines, and AB3DMOT_libs.dist_metrics.iou(metric='iou_3d') of box pairs (labels vs AB3DMOT's
tracks, and random ones).
"""
from __future__ import annotations

import gzip
import json
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
KITTI = ROOT / "data" / "kitti"
THRESHOLDS = ("0.25", "0.5", "0.7")
FILES = ("scripts/KITTI", "AB3DMOT_libs/__init__.py", "AB3DMOT_libs/box.py",
         "AB3DMOT_libs/dist_metrics.py", "AB3DMOT_libs/kitti_oxts.py")
# case -> (tracks folder relative to the repository root or a `robmot track` command's output,
# how it was made)
CASES = {
    "ab3dmot_pointrcnn": ("data/kitti/reference/ab3dmot/pointrcnn", None),
    "ab3dmot_casa": ("data/kitti/reference/ab3dmot/casa", None),
    "robmot-code_pointrcnn": (None, "robmot track --preset pointrcnn --tracker robmot-code "
                                    "--calib data/kitti/calib data/kitti/detections/pointrcnn "
                                    "OUT"),
    "robmot_casa": (None, "robmot track --preset casa --tracker robmot --calib data/kitti/calib "
                          "data/kitti/detections/casa OUT"),
}
VAL = ("0001", "0006", "0008", "0010", "0012", "0013", "0014", "0015", "0016", "0018", "0019")


def harness(git_dir: str, work: Path, casa: bool) -> Path:
    h = work / ("harness-casa" if casa else "harness")
    if h.exists():
        return h
    h.mkdir(parents=True)
    tar = subprocess.run(["git", f"--git-dir={git_dir}", "archive", "HEAD", *FILES],
                         check=True, capture_output=True).stdout
    subprocess.run(["tar", "x", "-C", str(h)], input=tar, check=True)
    (h / "xinshuo_io.py").write_text("def fileparts(*a, **k):  # kitti_oxts imports it\n"
                                     "    raise NotImplementedError\n")
    seqmap = h / "scripts/KITTI/evaluate_tracking.seqmap.val"
    if casa:
        seqmap.write_text("".join(line for line in seqmap.read_text().splitlines(True)
                                  if not line.startswith("0019")))
    return h


def sequences(h: Path) -> list[str]:
    return [line.split()[0] for line in
            (h / "scripts/KITTI/evaluate_tracking.seqmap.val").read_text().splitlines()]


def tracks_dir(case: str, work: Path) -> Path:
    folder, command = CASES[case]
    if folder is not None:
        return ROOT / folder
    out = work / "tracks" / case
    if not out.exists():
        cmd = command.replace("OUT", str(out)).split()
        subprocess.run([sys.executable, "-c", "import sys; from sim.cli import main; "
                        "sys.exit(main(sys.argv[1:]))", *cmd[1:]], cwd=ROOT, check=True,
                       env=dict(os.environ, PYTHONPATH=str(ROOT)))
    return out


def link(h: Path, case: str, src: Path) -> None:
    d = h / "results/KITTI" / case / "data_0"
    d.mkdir(parents=True, exist_ok=True)
    for s in sequences(h):
        gz = src / f"{s}.txt.gz"
        data = gzip.decompress(gz.read_bytes()) if gz.exists() else (src / f"{s}.txt").read_bytes()
        (d / f"{s}.txt").write_bytes(data)


def parse(text: str) -> dict:
    passes = []
    line = r"evaluation with confidence threshold (\S+), recall (\S+?)=*\n.*\n(.*)\n"
    for m in re.finditer(line, text):
        v = m.group(3).split()
        passes.append([float(m.group(1)), float(m.group(2)), float(v[0]), float(v[1]),
                       float(v[2]), int(v[5]), int(v[6]), int(v[11]), int(v[12]), int(v[13])])
    best = text.split("best results with single threshold")[-1]

    def entry(name):
        return float(re.search(re.escape(name) + r"\s+(\S+)", best).group(1))

    avg = re.search(r"sAMOTA  AMOTA  AMOTP \n(\S+) (\S+) (\S+)", text)
    return {"sAMOTA": float(avg.group(1)), "AMOTA": float(avg.group(2)),
            "AMOTP": float(avg.group(3)),
            "MOTA": entry("Multiple Object Tracking Accuracy (MOTA)"),
            "MOTP": entry("Multiple Object Tracking Precision (MOTP)"),
            "IDSW": int(entry("ID-switches")), "Frag": int(entry("Fragmentations")),
            "FP": int(entry("False Positives")), "FN": int(entry("False Negatives")),
            "TP": int(entry("True Positives")), "MT": entry("Mostly Tracked"),
            "ML": entry("Mostly Lost"), "recall_points": len(passes),
            "sweep": passes}


def iou_pairs(h: Path) -> list:
    sys.path.insert(0, str(h))
    os.environ["NUMBA_DISABLE_JIT"] = "1"
    import numpy as np
    from AB3DMOT_libs.box import Box3D
    from AB3DMOT_libs.dist_metrics import iou

    def box(r):
        b = Box3D()
        b.h, b.w, b.l, b.x, b.y, b.z, b.ry = r
        return b

    def rows(path, frame):
        return [[float(v) for v in f[10:17]] for f in
                (line.split() for line in gzip.open(path, "rt"))
                if int(f[0]) == frame and f[2] in ("Car", "Van")]

    pairs = []
    for seq, frame in (("0001", 30), ("0006", 100), ("0008", 200), ("0010", 50)):
        for a in rows(KITTI / f"label_02/{seq}.txt.gz", frame):
            for b in rows(KITTI / f"reference/ab3dmot/pointrcnn/{seq}.txt.gz", frame):
                if np.hypot(a[3] - b[3], a[5] - b[5]) < 6:
                    pairs.append((a, b))
    rng = np.random.default_rng(7)
    for _ in range(60):
        a = [rng.uniform(1, 2.5), rng.uniform(1, 2.5), rng.uniform(2, 6), rng.uniform(-5, 5),
             rng.uniform(0, 3), rng.uniform(5, 40), rng.uniform(-np.pi, np.pi)]
        b = list(a)
        for k in range(3):
            b[k] *= rng.uniform(0.6, 1.4)
        b[3] += rng.normal(0, 1)
        b[4] += rng.normal(0, 0.4)
        b[5] += rng.normal(0, 1.5)
        b[6] += rng.normal(0, 0.8)
        pairs.append((a, b))
    out = []
    for a, b in pairs:
        a, b = [round(v, 6) for v in a], [round(v, 6) for v in b]
        out.append({"a": a, "b": b, "iou3d": float(iou(box(a), box(b), metric="iou_3d"))})
    return out


def main(argv) -> int:
    git_dir, work = argv[0], Path(argv[1]).resolve()
    parse_only = "--parse-only" in argv
    commit = subprocess.run(["git", f"--git-dir={git_dir}", "rev-parse", "HEAD"], check=True,
                            capture_output=True, text=True).stdout.strip()
    cases = {}
    for case, (folder, command) in CASES.items():
        h = harness(git_dir, work, casa=case.endswith("casa"))
        if not parse_only:
            link(h, case, tracks_dir(case, work))
        by = {}
        for t in THRESHOLDS:
            out = h / f"out_{case}_{t}.txt"
            if not parse_only:
                env = dict(os.environ, NUMBA_DISABLE_JIT="1", PYTHONPATH=".")
                with open(out, "w") as fh:
                    subprocess.run([sys.executable, "scripts/KITTI/evaluate.py", case, "1", "3D",
                                    t], cwd=h, env=env, stdout=fh, stderr=subprocess.STDOUT,
                                   check=True)
            if out.exists() and "Thank you for participating" in out.read_text():
                by[t] = parse(out.read_text())
        if not by:
            print(f"{case}: no output of AB3DMOT's evaluation in {h}, left out")
            continue
        cases[case] = {"tracks": folder, "made_by": command, "sequences": sequences(h),
                       "thresholds": by}
    doc = {
        "what": "AB3DMOT's KITTI 3D MOT evaluation (class Car) printed by its own code on the "
                "vendored labels (data/kitti/label_02 = its scripts/KITTI/label), split val",
        "ab3dmot": {"repository": "github.com/xinshuoweng/AB3DMOT", "commit": commit,
                    "command": "NUMBA_DISABLE_JIT=1 PYTHONPATH=. python scripts/KITTI/evaluate.py "
                               "<case> 1 3D <threshold>",
                    "harness": "tests/sim/data/ab3dmot_eval3d.py (its docstring: what is copied, "
                               "the xinshuo_io stub, CasA's seqmap without 0019)"},
        "sweep_columns": ["threshold", "recall", "sMOTA", "MOTA", "MOTP", "IDSW", "Frag", "TP",
                          "FP", "FN"],
        "cases": cases,
        "iou_pairs": iou_pairs(harness(git_dir, work, casa=False)),
    }
    dest = Path(__file__).with_suffix(".json")
    dest.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {dest}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
