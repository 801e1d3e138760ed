"""Reproduce a real-KITTI report from the data in this repository.

  robmot reproduce                      # kitti_real: the paper's tables -> reports/kitti_real
  robmot reproduce range_dt             # range-adaptive D_t -> reports/range_adaptive_dt
  robmot reproduce peers                # RobMOT vs CasTrack and AB3DMOT -> reports/peers
  robmot reproduce --out my_report --tracks out/kitti_real --workers 2

kitti_real: tracks KITTI val (0001 0006 0008 0010 0012 0013 0014 0015 0016 0018 0019; CasA
without 0019, which its files lack) with each of the four detectors (CasA, PointRCNN, PV-RCNN,
SECOND) and each variant — robmot (the paper), robmot-code (the authors' code choices), each
code choice alone, robmot-no-dt, robmot-code without D_t, robmot(-code) without validity — with
the paper's appendix presets, scores every run and the reference outputs of the authors' C++,
CasTrack and AB3DMOT with `robmot eval`, estimates D_t from the labels as `robmot calibrate`
does, and writes OUT/README.md (tables beside the paper's Tables ref_analysis and
w_wo_track_val, findings worded from the numbers) and a figure.

range_dt: fits D_t constant and by range (sigma^2(r) = a + b r^2) on train-minus-val, tracks
val with robmot and robmot-code under the appendix constant, the refit constant and the range
model, and scores them overall and per range bin (0-30, 30-50, 50+ m).

peers: RobMOT, robmot-no-dt, CasTrack and AB3DMOT (each with its own configuration per detector,
nothing tuned) in two studies through the labelled detector profiles (scenarios/studies/
peers_occlusion.yaml: drift and re-identification against occlusion length; peers_stress.yaml:
distant objects by range bin, ghost storm, dense traffic), on real KITTI val beside the
vendored reference outputs of CasTrack and AB3DMOT, and on replays of val (3 seeds); paired by
seed; each of the paper's comparative claims set against the numbers (sim/experiments/peers.py).

The track files and a results.json stay in --tracks. No ego poses exist here: every tracker
runs in the sensor frame. Every number is deterministic: a rerun writes the same report.
"""
from __future__ import annotations

import sys
from pathlib import Path

from sim.base.errors import UserError

REPORTS = {"kitti_real": "reports/kitti_real", "range_dt": "reports/range_adaptive_dt",
           "peers": "reports/peers"}


def add_arguments(p) -> None:
    p.add_argument("report", nargs="?", default="kitti_real", choices=tuple(REPORTS),
                   help="which report: kitti_real (default), range_dt or peers")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="where the report goes (README.md + PNGs; default reports/kitti_real "
                        "or reports/range_adaptive_dt)")
    p.add_argument("--tracks", default=None, metavar="DIR",
                   help="where the track files and results.json go (default out/<report>)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="processes (default: 2, or fewer cores)")


def run(args) -> int:
    # here: start-up of every command (loads numpy)
    from sim.io.outdir import REPORT, REPRODUCE, check_target

    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers: expected >= 1, got {args.workers}")
    out = Path(args.out or REPORTS[args.report])
    tracks = Path(args.tracks or f"out/{args.report}")
    check_target(out, REPORT, "--out")          # before a minute of work
    check_target(tracks, REPRODUCE, "--tracks")
    cmd = "robmot reproduce" + ("" if args.report == "kitti_real" else f" {args.report}")
    if args.out is not None and out != Path(REPORTS[args.report]):
        cmd += f" --out {args.out}"

    def progress(i, total, rec):
        name = rec.get("name") or f"{rec['tracker']} {rec['model']}"
        print(f"[{i:2d}/{total}] {rec['detector']:9s} {name:28s} HOTA "
              f"{rec['summary']['HOTA']:.2f}  ({rec['wall_s']:.1f} s)", file=sys.stderr,
              flush=True)

    if args.report == "kitti_real":
        # here: start-up of every command (loads numpy, scipy, numba, yaml)
        from sim.experiments.kitti_real import jobs, run, write_report

        print(f"reproduce kitti_real: {len(jobs())} runs (tracking + scoring) and 12 D_t "
              f"estimates on {args.workers or 2} processes", file=sys.stderr)
        res = run(tracks, args.workers, progress)
    elif args.report == "peers":
        # here: start-up of every command (loads numpy, scipy, numba, yaml, tqdm)
        from sim.experiments import peers

        print(f"reproduce peers: 2 studies ({len(peers.TRACKERS)} trackers), real KITTI val and "
              f"{peers.REPLAY_SEEDS} replays per detector on {args.workers or 2} processes",
              file=sys.stderr)
        res = peers.run(tracks, args.workers,
                        lambda msg: print(msg, file=sys.stderr, flush=True))
        write_report = peers.write_report
    else:
        # here: start-up of every command (loads numpy, scipy, numba, yaml, tqdm)
        from sim.experiments import range_dt

        print("reproduce range_dt: 4 D_t fits, 36 runs (tracking + scoring per range bin) on "
              f"{args.workers or 2} processes", file=sys.stderr)
        res = range_dt.run(tracks, args.workers, progress)
        write_report = range_dt.write_report
    path = write_report(res, out, cmd)
    print(f"report: {path} ({res['wall_s']:.0f} s)", file=sys.stderr)
    return 0
