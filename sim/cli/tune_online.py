"""Tune an online RobMOT for each of the four vendored detectors; write reports/online_tuning.

  robmot tune-online                                 # report into reports/online_tuning
  robmot tune-online --out my_report --work out/online_tuning --budget 50

For CasA, PointRCNN, PV-RCNN and SECOND: `robmot tune` on train-minus-val from the appendix
preset with output=online fixed (200 trials, seed 0), and the same in simulation
(parked_drift + dense_traffic × 3 seeds with the detector's noise profile, 60 trials); the
searches and preset files go to --work, where a rerun resumes or skips them. Then the tuned
configuration, the paper's presets (robmot, online), robmot-code (retrospective), the tuned
thresholds with retrospective output and the simulation-tuned ones are scored on val and
train-minus-val, and OUT/README.md, its figures and OUT/presets/*.yaml are written.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

from sim.base.errors import UserError


def add_arguments(p) -> None:
    p.add_argument("--out", default="reports/online_tuning", metavar="DIR",
                   help="where the report goes (default reports/online_tuning)")
    p.add_argument("--work", default="out/online_tuning", metavar="DIR",
                   help="searches, preset files, track files, results.json "
                        "(default out/online_tuning)")
    p.add_argument("--budget", type=int, default=200, metavar="N", help="trials per detector")
    p.add_argument("--sim-budget", type=int, default=60, metavar="N",
                   help="trials per detector in simulation (default 60)")
    p.add_argument("--check-budget", type=int, default=0, metavar="N",
                   help="also resume a copy of each search to N trials: does a longer search "
                        "move the result? (the shipped presets stay the --budget ones)")
    p.add_argument("--workers", type=int, default=2, metavar="N", help="processes (default 2)")
    p.add_argument("--quiet", action="store_true", help="no line per trial")


def run(args) -> int:
    # here, not at the top: the experiment's imports are slow (start-up of every command)
    from sim.experiments.online_tuning import BUDGET, SIM_BUDGET, online_tuning

    for name in ("budget", "sim_budget"):
        if getattr(args, name) < 1:
            raise UserError(f"--{name.replace('_', '-')} {getattr(args, name)}: expected at "
                            "least 1 trial")
    if args.workers < 1:
        raise UserError(f"--workers {args.workers}: expected at least 1")

    def progress(det, trial, best, done, total):       # trial values: percent
        if not args.quiet and (done % 10 == 0 or done == total):
            print(f"{time.strftime('%H:%M:%S')} {det:9s} {done:3d}/{total} done  trial "
                  f"{trial.number}  HOTA {trial.value:6.2f}  best "
                  f"{best.value:6.2f} (trial {best.number})", file=sys.stderr,
                  flush=True)

    cmd = "robmot tune-online" + "".join(
        f" --{k} {v}" for k, v, d in (("out", args.out, "reports/online_tuning"),
                                     ("work", args.work, "out/online_tuning"),
                                     ("budget", args.budget, BUDGET),
                                     ("sim-budget", args.sim_budget, SIM_BUDGET),
                                     ("check-budget", args.check_budget, 0),
                                     ("workers", args.workers, 2)) if v != d)
    # here: start-up of every command (loads numpy)
    from sim.io.outdir import (
        TUNE_ONLINE_WORK,
        TUNED_REPORT,
        adopt_hint,
        check_distinct,
        check_target,
        claim_folder,
    )

    check_distinct({"--out": args.out, "--work": args.work})
    check_target(Path(args.out), TUNED_REPORT, "--out")       # before the searches
    # --work holds the searches and is rewritten piece by piece: only a folder it marked as
    # its own, or a new one
    claim_folder(Path(args.work), TUNE_ONLINE_WORK, "--work", hint=adopt_hint(TUNE_ONLINE_WORK))
    path = online_tuning(Path(args.work), Path(args.out), args.budget, args.workers, progress,
                         cmd, sim_budget=args.sim_budget, check=args.check_budget)
    print(f"report: {path}", file=sys.stderr)
    return 0
