"""Fit a tracker's thresholds to a detector: an Optuna search scored by `robmot eval`.

  robmot tune --detections data/kitti/detections/casa --preset casa --set output=online \\
      --calib data/kitti/calib --out tuned/casa-online.yaml            # 200 trials
  robmot tune --detections my_det --labels my_labels --calib my_calib --preset pvrcnn \\
      --fields alpha_legit,alpha_nconf,alpha_conf --budget 50 --out tuned/mine.yaml
  robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile second \\
      --preset second --out tuned/second-sim.yaml                       # no labels needed
  robmot tune ... --executor ray --address auto                        # trials on a cluster

Searches the TrackerConfig fields that are thresholds (alpha_legit, alpha_nconf, alpha_conf,
sigma, sigma_est_certainty, score_floor; baseline_score_threshold and baseline_max_age with
use_validity=false) with Optuna's TPE, seeded. Each trial tracks the tuning split (--split,
default train-minus-val: never the val split the KITTI tables report) with the preset, the
fixed --set fields and the trial's values, exactly as `robmot track` would, and scores it as
`robmot eval` does (TrackEval Kitti2DBox, Car, no range bins); the objective is --objective
(HOTA, MOTA, IDF1, DetA or AssA) of the combined split. Trial 0 is the start configuration
itself. On simulated data a trial is a small study instead — each scenario × seed with the
detector profile (--profile, default the preset's detector), tracker robmot — and the
objective is the mean over its runs.

Ranges: score-unit fields from the tuning data's detection scores, metric fields fixed (see
`sim/tune/space.py`); --range FIELD=LO:HI replaces one. --set fixes a field (also a switch:
--set output=online); fixed fields are not searched.

Writes FILE.yaml, a preset file (preset, set: the chosen values, tuned: the objective on the
tuning split, the data, budget, seed, space, date, version and this command) that `robmot
track --config`, `robmot run --config` and a scenario's `tracker.config:` take, and FILE.png
(the objective against each field, confirmation latency and FP). The search is stored in
FILE.optuna.journal: rerun the same command after Ctrl-C and it resumes; a larger --budget
continues it. A journal whose last write was cut short (a full disk, a killed copy) or that is
damaged is refused naming its first bad line, with the `truncate -s OFFSET FILE` command that
drops that line and what follows (the trials completed before it stay; an unfinished one is
asked again); the same command then resumes. Trials run in batches of one per worker
(--workers, default all cores; or Ray actors with --executor ray): the same seed and worker
count give the same trials.

Your own tracker (--tracker package.module:factory, docs/trackers.md): its settings are
searched instead, over the ranges its factory declares as `search_space` (or --range
SETTING=LO:HI); --tracker-set fixes one; FILE.yaml holds `tracker`, `set` and `tuned`, and
the summary prints the --tracker-set flags that use them.

Bad input (no threshold to search, --budget 0, a field that is not a threshold, labels and
detections with no sequence in common) is one line, exit 2.
"""
from __future__ import annotations

import signal
import sys


def add_arguments(p) -> None:
    from robmot.config import PRESETS  # here: when the parser is built (loads numpy)

    data = p.add_argument_group("data: real (labelled) ...")
    data.add_argument("--detections", metavar="DIR", help="KITTI detection files NNNN.txt(.gz)")
    data.add_argument("--labels", metavar="DIR", help="KITTI label files (default: the vendored "
                      "KITTI tracking training labels, data/kitti/label_02)")
    data.add_argument("--calib", metavar="DIR", help="calibration, as for robmot track")
    data.add_argument("--poses", metavar="DIR", help="per-frame LiDAR->world poses, as for "
                      "robmot track")
    data.add_argument("--split", default="train-minus-val", metavar="SPLIT",
                      help="the tuning split: train-minus-val (default), val, training, or a "
                           "list 0002,0005")
    sim = p.add_argument_group("... or simulated")
    sim.add_argument("--scenarios", metavar="A,B", help="scenario names or files, e.g. "
                     "parked_drift,dense_traffic")
    sim.add_argument("--study", metavar="FILE", help="a study file whose runs make one trial")
    sim.add_argument("--seeds", type=int, default=3, metavar="N",
                     help="seeds per scenario with --scenarios (default 3)")
    sim.add_argument("--profile", metavar="NAME", help="detector profile of the simulated "
                     "detections (default: the preset's detector)")
    cfg = p.add_argument_group("tracker and search")
    # here: when the parser is built (loads numpy, yaml)
    from sim.cli.tracker_args import add_tracker_arguments

    add_tracker_arguments(cfg, tracker_help=(
        "tune your own tracker (package.module:factory) instead of RobMOT: its settings are "
        "searched over its factory's search_space (and --range SETTING=LO:HI); FILE.yaml then "
        "holds tracker and set (docs/trackers.md)"),
        set_help="fix a setting of that tracker (repeatable)")
    cfg.add_argument("--preset", metavar="NAME", help=f"start preset: {', '.join(PRESETS)}")
    cfg.add_argument("--config", metavar="FILE", help="start from a preset file instead")
    cfg.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                     help="fix a TrackerConfig field, e.g. --set output=online (repeatable)")
    cfg.add_argument("--fields", metavar="A,B", help="the thresholds to search (default: every "
                     "threshold the switches use and --set does not fix)")
    cfg.add_argument("--range", action="append", default=[], metavar="FIELD=LO:HI",
                     help="a searched field's range (repeatable)")
    cfg.add_argument("--objective", default="HOTA", help="HOTA (default), MOTA, IDF1, DetA, AssA")
    cfg.add_argument("--budget", type=int, default=200, metavar="N",
                     help="trials in all (default 200; a resumed search counts its old ones)")
    cfg.add_argument("--seed", type=int, default=0, help="the sampler's seed (default 0)")
    run = p.add_argument_group("execution")
    run.add_argument("--executor", choices=("local", "ray"), default="local",
                     help="local process pool (default) or Ray actors")
    run.add_argument("--address", metavar="ADDR", help="with --executor ray: join this cluster")
    run.add_argument("--workers", type=int, metavar="N",
                     help="worker processes, = trials per batch (default: all cores)")
    p.add_argument("--out", required=True, metavar="FILE.yaml",
                   help="the preset file to write (the search goes to FILE.optuna.journal)")
    p.add_argument("--quiet", action="store_true", help="no line per trial")


def request(args):
    """The parsed arguments as a TuneRequest (checked for what needs no data)."""
    # here: start-up of every command (loads numpy)
    from sim.tune.options import TuneOptions

    return TuneOptions(
        out=args.out, detections=args.detections, labels=args.labels, calib=args.calib,
        poses=args.poses, split=args.split, scenarios=args.scenarios, study=args.study,
        seeds=args.seeds, profile=args.profile, tracker=args.tracker,
        tracker_set=tuple(args.tracker_set), preset=args.preset, config=args.config,
        set=tuple(args.set), fields=args.fields, range=tuple(args.range),
        objective=args.objective, budget=args.budget, seed=args.seed, executor=args.executor,
        address=args.address, workers=args.workers).request()


def print_trial(trial, best, done: int, budget: int, objective: str = "HOTA") -> None:
    """One line a trial: `done`/`budget` counts completed trials; every "trial N" is Optuna's
    trial number (the journal's and the summary's; failed or interrupted trials take numbers
    too, so N may pass `done`)."""
    vals = "  ".join(f"{k}={_short(v)}" for k, v in trial.values.items())
    tag = " (start)" if trial.start else ""
    print(f"{done:4d}/{budget} done  trial {trial.number}  {objective} "
          f"{trial.value:6.2f}  best {best.value:6.2f} "
          f"(trial {best.number})  "
          f"{trial.record['seconds']:.1f} s  {vals}{tag}", file=sys.stderr, flush=True)


def _short(v) -> str:
    return str(v) if isinstance(v, int) else f"{v:.4g}"


def _interrupt(signum, frame):
    raise KeyboardInterrupt      # SIGTERM ends a search as Ctrl-C does: batch marked, pool closed


def run(args) -> int:
    from sim.tune.driver import tune  # here: start-up of every command

    req = request(args)
    signal.signal(signal.SIGTERM, _interrupt)
    progress = None if args.quiet else (
        lambda t, b, n, total: print_trial(t, b, n, total, req.objective))
    try:
        res = tune(req, progress)
    except KeyboardInterrupt:
        from sim.tune.search import db_path  # here: start-up of every command (loads numpy)

        print(f"\ninterrupted: the finished trials are saved in {db_path(req.out)}; run the "
              "same command again to resume", file=sys.stderr)
        raise
    for line in res.notes:
        print(line, file=sys.stderr)
    print(summary(res, req))
    return 0


def summary(res, req) -> str:
    o = res.outcome
    from sim.tune.driver import _data_line  # here: start-up of every command

    ran = (f"{o.ran} trials in {o.wall_s:.0f} s on {o.workers} worker"
           f"{'s' if o.workers != 1 else ''} (median {o.trial_s:.2f} s a trial)"
           if o.ran else "no trial to run")
    lines = [f"robmot tune: {ran}; {len(o.trials)} of budget {req.budget} done"
             + (f" ({o.resumed} from an earlier start)" if o.resumed else "")]
    start = o.start
    lines.append(f"{req.objective} on {_data_line(res.data)}: "
                 + (f"start {start.value:.2f} -> " if start else "")
                 + f"best {o.best.value:.2f} (trial {o.best.number})")
    for k, v in o.best.values.items():
        was = f"{_short(start.values[k])} -> " if start else ""
        lines.append(f"  {k:20s} {was}{_short(v)}")
    if req.plugin:
        from sim.tune.driver import tracker_set_flags  # here: start-up of every command

        lines.append(f"use: --tracker {req.tracker} "
                     f"{tracker_set_flags({**req.tracker_set, **o.best.values})}")
    lines.append(f"wrote {res.preset_file} (search: {res.db}"
                 + (f"; figure: {res.figure}" if res.figure else "") + ")")
    return "\n".join(lines)
