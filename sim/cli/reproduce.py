"""Reproduce the paper's KITTI validation tables on the real detections in this repository.

  robmot reproduce                                  # report into reports/kitti_real
  robmot reproduce --out my_report --tracks out/kitti_real --workers 2

Tracks KITTI val (0001 0006 0008 0010 0012 0013 0014 0015 0016 0018 0019; CasA without 0019,
which its files lack) with each of the four detectors (CasA, PointRCNN, PV-RCNN, SECOND) and
each variant — robmot (the paper), robmot-code (the authors' code choices), each code choice
alone, robmot-no-dt, robmot-code without D_t, robmot-no-validity — with the paper's appendix
presets, scores every run and the reference outputs of the authors' C++, CasTrack and AB3DMOT
with `robmot eval`, estimates D_t from the labels as `robmot calibrate` does, and writes
OUT/README.md (tables beside the paper's Tables ref_analysis and w_wo_track_val, findings
worded from the numbers) and OUT/fig_kitti_val_hota.png. The track files and a results.json
stay in --tracks. No ego poses exist here: every tracker runs in the sensor frame.
"""
from __future__ import annotations

import sys
from pathlib import Path


def add_arguments(p) -> None:
    p.add_argument("--out", default="reports/kitti_real", metavar="DIR",
                   help="where the report goes (README.md + PNG; default reports/kitti_real)")
    p.add_argument("--tracks", default="out/kitti_real", metavar="DIR",
                   help="where the track files and results.json go (default out/kitti_real)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="processes (default: 2, or fewer cores)")


def run(args) -> int:
    from sim.errors import UserError
    from sim.eval.reproduce import jobs, reproduce, write_report

    from sim.io.outdir import REPORT, REPRODUCE, check_target

    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers: expected >= 1, got {args.workers}")
    check_target(Path(args.out), REPORT, "--out")          # before a minute of work
    check_target(Path(args.tracks), REPRODUCE, "--tracks")
    n = len(jobs())
    res_workers = lambda a: a.workers or 2  # noqa: E731

    def progress(i, total, rec):
        print(f"[{i:2d}/{total}] {rec['detector']:9s} {rec['name']:24s} HOTA "
              f"{100 * rec['summary']['HOTA']:.2f}  ({rec['wall_s']:.1f} s)", file=sys.stderr,
              flush=True)

    print(f"reproduce: {n} runs (tracking + scoring) and 12 D_t estimates on {res_workers(args)} "
          "processes", file=sys.stderr)
    res = reproduce(Path(args.tracks), args.workers, progress)
    cmd = "robmot reproduce" + ("" if args.out == "reports/kitti_real" else f" --out {args.out}")
    path = write_report(res, Path(args.out), cmd)
    print(f"report: {path} ({res['wall_s']:.0f} s)", file=sys.stderr)
    return 0
