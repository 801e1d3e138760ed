"""Run a noise study: every run of a study file, resumable, into one results table.

  robmot study smoke --out out/smoke                      # scenarios/studies/smoke.yaml
  robmot study scenarios/studies/demo.yaml --out out/demo --workers 2
  robmot study big.yaml --out out/big --executor ray                  # a local Ray instance
  robmot study big.yaml --out out/big --executor ray --address auto   # join a Ray cluster

STUDY is a study file, or the name of one in scenarios/studies/. DIR gets study.yaml (the
study as run), results.d/<run_id>.json (one record per finished run, written as it comes in),
results.parquet (one row per run: run_id, study, scenario, tracker, seed, every parameter by
its dotted key, every metric, range bins as METRIC@BIN, wall_s; rates such as HOTA, MOTA,
reid_rate in percent, 0-100, as the metadata key robmot.units says) and, unless --no-report,
the report. Rerunning the same command into the same DIR resumes: finished runs are skipped, so
Ctrl-C is safe. Same study => same table on either executor. A wrong study file gives one
error naming the file and the field, exit code 2, and nothing runs; failed runs (tracebacks
in DIR/errors.d/) give exit code 1 and are retried on the next start.
"""
from __future__ import annotations

import sys
from pathlib import Path

from sim.base.errors import UserError
from sim.base.paths import REPO_ROOT


def add_arguments(p) -> None:
    p.add_argument("study", metavar="STUDY", help="study file, or a name in scenarios/studies/")
    p.add_argument("--out", required=True, metavar="DIR", help="study folder (resumed if it "
                                                                "holds this study's results)")
    p.add_argument("--executor", choices=("local", "ray"), default="local",
                   help="local: a process pool on this machine (default); ray: Ray tasks")
    p.add_argument("--address", default=None, metavar="ADDR",
                   help="with --executor ray: join this Ray cluster ('auto', host:port, "
                        "ray://host:10001) instead of starting a local instance")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes (local) or CPUs of the local Ray instance "
                        "(default: all cores)")
    p.add_argument("--keep-runs", action="store_true",
                   help="also write every run's folder (KITTI files, metrics.json, config) "
                        "under DIR/runs/<run_id>/")
    # here: when the parser is built (loads numpy, yaml)
    from sim.cli.tracker_args import add_tracker_arguments

    add_tracker_arguments(p, repeatable=True, tracker_help=(
        "run these trackers instead of the study file's `trackers:` (repeatable): built-in "
        "names or your own package.module:factory"), set_help=(
        "a setting of the tracker(s) for every run (tracker.set.KEY in the study's set:), "
        "VALUE a YAML scalar; sweep one with grid: {tracker.set.KEY: [...]} in the study file"))
    p.add_argument("--no-report", action="store_true", help="do not write the report")
    p.add_argument("--quiet", action="store_true", help="no progress bars")


def resolve_study(arg: str) -> Path:
    p = Path(arg)
    # a bare name is a study in scenarios/studies/ unless a FILE of that name is here
    if p.suffix in (".yaml", ".yml") or p.is_file() or len(p.parts) > 1:
        return p
    return REPO_ROOT / "scenarios" / "studies" / f"{p.name}.yaml"


def run(args) -> int:
    # here: start-up of every command (loads numpy, yaml, tqdm)
    from sim.study import load_study, run_study

    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers: expected an integer >= 1, got {args.workers}")
    # here: start-up of every command (loads numpy, yaml)
    from sim.cli.tracker_args import check_tracker, parse_tracker_set

    for t in args.tracker or ():
        check_tracker(t)
    study = load_study(resolve_study(args.study), trackers=args.tracker,
                       tracker_set=parse_tracker_set(args.tracker_set))
    if not args.no_report:       # a report.md or fig_*.png of a user's: refused before the runs
        # here: start-up of every command (loads numpy)
        from sim.io.outdir import STUDY_REPORT, check_files

        check_files(Path(args.out), STUDY_REPORT, "--out")
    print(f"study {study.name}: {len(study.runs)} runs "
          f"({len(study.scenario_files)} scenarios) -> {args.out}", file=sys.stderr)
    outcome = run_study(study, args.out, executor=args.executor, workers=args.workers,
                        address=args.address, keep_runs=args.keep_runs,
                        progress=not args.quiet)
    print(f"study {study.name}: {outcome.line()}", file=sys.stderr)
    if not args.no_report:
        write_study_report(Path(args.out))
    return 1 if outcome.failed else 0


def write_study_report(out_dir: Path) -> None:
    from sim.report import write_report  # here: start-up of every command

    path = write_report(out_dir)
    print(f"report: {path if path is not None else out_dir}", file=sys.stderr)
