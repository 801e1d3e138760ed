"""The simulated detector against the real one on KITTI val → reports/sim_to_real.

  robmot sim-to-real                                  # 4 detectors x 5 seeds, report
  robmot sim-to-real --detectors casa --seeds 2 --out my_report

Each detector's profile (data/profiles, fitted on train-minus-val by `robmot fit-profile`)
replays every val sequence once per seed (the kitti_replay scenario); the replayed detections
and the real ones go through the same `robmot track` (robmot and robmot-code, appendix preset)
and `robmot eval`, and through the same detector statistics (recall by range bin and KITTI
occlusion level, score quantiles, false boxes a frame, false-box run lengths, D_t). The report
puts them side by side with mean ± 95 % interval over seeds, says which targets (|ΔHOTA| <= 2,
|ΔMOTA| <= 3, recall per range bin within 0.05) are met and which statistic a miss comes from,
and compares the sensor's visibility with KITTI's occlusion and truncation labels. A profile
fitted on any val sequence is refused. Replays and tracks stay in --work.
"""
from __future__ import annotations

import sys
from pathlib import Path


def add_arguments(p) -> None:
    p.add_argument("--detectors", default="casa,pointrcnn,pvrcnn,second", metavar="LIST",
                   help="detectors with a profile in --profiles (default all four)")
    p.add_argument("--seeds", type=int, default=5, metavar="N", help="replays per detector "
                   "(seeds 0..N-1; default 5)")
    p.add_argument("--profiles", default=None, metavar="DIR",
                   help="folder of <detector>.yaml profiles (default data/profiles)")
    p.add_argument("--out", default="reports/sim_to_real", metavar="DIR",
                   help="report folder (README.md + PNG; default reports/sim_to_real)")
    p.add_argument("--work", default="out/sim_to_real", metavar="DIR",
                   help="replays, tracks and results.json (default out/sim_to_real)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="processes (default 2)")
    p.add_argument("--no-in-sample", action="store_true",
                   help="skip the replay of each profile's own fit sequences")


def run(args) -> int:
    # here, not at the top: the experiment's imports are slow (start-up of every command)
    from sim.base.errors import UserError
    from sim.experiments.sim_to_real import run as sim_to_real
    from sim.experiments.sim_to_real import visibility_table, write_report

    dets = tuple(d.strip() for d in args.detectors.split(",") if d.strip())
    if not dets:
        raise UserError("--detectors: expected at least one detector, e.g. casa,second")
    if args.seeds < 2:
        raise UserError(f"--seeds: expected >= 2 (an interval needs two), got {args.seeds}")
    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers: expected >= 1, got {args.workers}")
    from sim.io.outdir import (
        REPORT,
        SIM_TO_REAL_WORK,
        adopt_hint,
        check_apart,
        check_claim,
        check_target,
    )

    check_apart(args.out, "--out", args.work, "--work")  # the same or nested: before any work
    check_target(Path(args.out), REPORT, "--out")        # before minutes of work
    # --work is replaced piece by piece: only a folder it marked as its own, or a new one
    # (validate marks it once its own checks pass, before it writes there)
    check_claim(Path(args.work), SIM_TO_REAL_WORK, "--work", hint=adopt_hint(SIM_TO_REAL_WORK))
    res = sim_to_real(dets, args.seeds, args.profiles, args.work, in_sample=not args.no_in_sample,
                      workers=args.workers,
                      progress=lambda m: print(m, file=sys.stderr, flush=True))
    vis = visibility_table()
    cmd = "robmot sim-to-real" + (
        "" if args.out == "reports/sim_to_real" else f" --out {args.out}"
    )
    if args.detectors != "casa,pointrcnn,pvrcnn,second":
        cmd += f" --detectors {args.detectors}"
    if args.seeds != 5:
        cmd += f" --seeds {args.seeds}"
    path = write_report(res, args.out, cmd, visibility=vis)
    print(f"report: {path} ({res['seconds']:.0f} s)", file=sys.stderr)
    return 0
