"""Simulate a scenario, track it, score it, and write a run folder.

  robmot run parked_drift --seed 0 --out runs/pd
  robmot run scenarios/ghost_storm.yaml --out runs/gs --tracker robmot-no-validity
  robmot run dense_traffic --out runs/dt --preset pvrcnn --set noise.sigma_scale=2
  robmot run dense_traffic --out runs/dt2 --config tuned/pvrcnn.yaml     # a preset file
  robmot run parked_drift --out runs/other --tracks-from their_results/   # score other tracks
  robmot run prolonged_occlusion --out runs/mine --tracker mypkg.tracking:make_tracker \
      --tracker-set max_age=30                                            # your own tracker

SCENARIO is a scenario file, or the name of one in scenarios/. The run folder holds
truth/0000.txt (KITTI labels, not-evaluable truth as DontCare), detections/0000.txt,
detections_meta/0000.txt, tracks/0000.txt (every live track row: KITTI tracking's 18 columns
in the camera coordinates of each frame's ego, reported rows as Car and the others as DontCare,
then the tracker's state; docs/testbed.md), metrics.json and config.yaml (the resolved
configuration and seeds). HOTA, MOTA and every rate are in percent (0-100) in the printed
line and in metrics.json, which says so ("units": {"rates": "percent"}); counts stay counts.
The same scenario and seed give byte-identical files. A wrong scenario file or --set gives one
error naming the file and the field, exit code 2, and nothing written.
"""
from __future__ import annotations

import sys
from pathlib import Path

from sim.base.errors import ConfigError, UserError


def add_arguments(p) -> None:
    p.add_argument("scenario", metavar="SCENARIO", help="scenario file or name in scenarios/")
    p.add_argument("--seed", type=int, default=None, help="root seed (default: the scenario's)")
    p.add_argument("--out", required=True, metavar="DIR", help="run folder to write")
    # here: when the parser is built (loads numpy, yaml)
    from sim.cli.tracker_args import add_tracker_arguments

    add_tracker_arguments(p, default_text="the scenario's tracker.name")
    p.add_argument("--preset", default=None, metavar="NAME",
                   help="tracker preset (default: the scenario's tracker.preset)")
    p.add_argument("--config", default=None, metavar="FILE",
                   help="a preset file (YAML, as `robmot tune` writes) instead of the "
                        "scenario's tracker preset")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="overrides",
                   help="override a scenario field by dotted path, e.g. noise.sigma_scale=2, "
                        "tracker.set.use_dt_noise=false, duration=10 (repeatable)")
    p.add_argument("--rerun", default=None, metavar="FILE",
                   help="also write a rerun recording (.rrd) of the run")
    p.add_argument("--tracks-from", default=None, metavar="DIR",
                   help="score tracks written for this scenario and seed (DIR/tracks/0000.txt, "
                        "DIR/0000.txt or a file) instead of tracking: a run folder's tracks "
                        "reproduce its metrics exactly; a plain KITTI tracking file gets the "
                        "metrics its columns support, the others null with the reason")
    p.add_argument(
        "--no-cache",
        action="store_true",
        help="recompute the truth, ignore (and do not fill) the truth cache (where: see below)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args) -> int:
    # here: start-up of every command (loads numpy, yaml)
    from sim.cli.tracker_args import renamed, tracker_overrides
    from sim.run.runner import run_scenario, summary_line
    from sim.run.scenario import load_scenario

    overrides = list(args.overrides)
    if args.seed is not None:
        overrides.append(f"seed={args.seed}")
    overrides += tracker_overrides(args)     # --tracker checked first: an error names the flag
    if args.preset is not None and args.config is not None:
        raise UserError("give --preset or --config, not both")
    if args.preset is not None:
        overrides.append(f"tracker.preset={args.preset}")
    if args.config is not None:
        # relative to here, not to the scenario file; the file's preset replaces the scenario's
        overrides += [f"tracker.config={Path(args.config).resolve()}", "tracker.preset="]
    try:
        scenario = load_scenario(args.scenario, overrides)
    except ConfigError as exc:
        raise renamed(exc, args) from None
    if args.rerun:                       # checked before the run, not found after it
        # here: start-up of every command (loads numpy)
        from sim.io.outdir import check_output_file

        check_output_file(args.rerun, "--rerun")
    # here: start-up of every command (loads numpy)
    from sim.viz.recording import run_logger, write_recording

    rerun_log = run_logger() if args.rerun else None
    result = run_scenario(scenario, out_dir=args.out, use_cache=not args.no_cache,
                          progress=not args.quiet and scenario.n_frames >= 500,
                          tracks_from=args.tracks_from)
    if rerun_log is not None:
        write_recording(Path(args.out) if args.out else None, Path(args.rerun),
                        lambda tmp: rerun_log(result, tmp), "--rerun")
    print(summary_line(result), file=sys.stderr)
    return 0
