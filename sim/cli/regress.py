"""Run the regression suite and compare a tracker with the committed baseline.

  robmot regress                                 # robmot vs scenarios/regress/baseline-robmot.json
  robmot regress --tracker robmot-no-dt --junit out/regress.xml
  robmot regress --case ghost_storm --case parked_drift --workers 2
  robmot regress --update                          # rewrite the baseline (only when asked)
  robmot regress --tracker mypkg.mod:make_tracker --update   # baseline-mypkg.mod-make_tracker.json

Baselines are per tracker: scenarios/regress/baseline-<tracker>.json, the tracker's name made
file-safe (characters other than letters, digits, '.', '_', '-' become '-'). --update writes
the tracker's own file (or --baseline FILE; from an installed wheel, whose shipped baselines
are read-only, --baseline FILE is required) and says which; it refuses, exit 2, to replace a
file whose `tracker` field names another tracker unless --force is given. Without --update
the tracker's own file is used when it exists, else robmot's, with a note saying so.

The suite (scenarios/regress/suite.yaml) is short scenario runs × seeds. Per case and metric the
runs are compared with the baseline's seed by seed (runs are deterministic and a seed fixes
truth and sensor noise): a metric REGRESSES when every seed lost more than the metric's noise
(max(floor_abs, rel * |value|) from the suite file), when the mean loss exceeds the noise
and its 95 % t-interval over the seeds excludes zero, or when the mean lost more than the
seed spread allows (the file's tolerance); a gain never fails. Prints scenario |
metric | baseline | now | now-baseline (mean ± 95 % CI over seeds) | noise | seeds worse |
verdict (ok, better, REGRESSED, n/a = undefined in the baseline) | rule (paired, or unpaired
with the reason: then the mean may move by the file's tolerance, see its tolerance_rule);
drift_coverage is printed beside the drift. Exit code 0 when nothing regressed, 1 on any
regression, 2 on a bad baseline/suite file or argument. Results are deterministic: the same
tracker gives the same numbers on every run and with any --workers. --update runs the suite
and atomically rewrites the baseline (per-seed values, and tolerances derived from the
seed-to-seed spread for the unpaired fallback). Rates (HOTA, MOTA, IDF1, reid_rate, ...)
are in percent, and their baseline values, noise and tolerances in percentage points (the
baseline's "units" field, the suite's `units:`); a baseline of format
robmot-regress-baseline/1 or a suite file without `units` holds fractions and is converted
when read (a tolerance of 0.02 there is 2 points).
"""
from __future__ import annotations

import sys

from sim.base.errors import UserError


def add_arguments(p) -> None:
    # here: when the parser is built (loads numpy, yaml)
    from sim.cli.tracker_args import add_tracker_arguments

    add_tracker_arguments(p, default="robmot")
    p.add_argument("--baseline", default=None, metavar="FILE",
                   help="baseline file, .json or .yaml (default: the tracker's own "
                        "scenarios/regress/baseline-<tracker>.json; without --update, "
                        "robmot's baseline-robmot.json when the tracker has none)")
    p.add_argument("--suite", default=None, metavar="FILE",
                   help="suite file (default: scenarios/regress/suite.yaml)")
    p.add_argument("--update", action="store_true",
                   help="run the suite and write this tracker's baseline with its numbers "
                        "(its own file unless --baseline is given)")
    p.add_argument("--force", action="store_true",
                   help="with --update: replace a baseline file made with another tracker "
                        "(refused without it)")
    p.add_argument("--junit", default=None, metavar="FILE", help="also write JUnit XML here")
    p.add_argument("--workers", type=int, default=1, metavar="N",
                   help="processes running scenarios in parallel (default 1; results do not "
                        "depend on it)")
    p.add_argument("--case", action="append", default=[], metavar="NAME", dest="cases",
                   help="check only this suite case (repeatable)")
    p.add_argument("--quiet", action="store_true", help="print only regressions and the summary")


def run(args) -> int:
    # here: start-up of every command (loads numpy, yaml)
    from sim.cli.tracker_args import check_tracker, parse_tracker_set
    from sim.regress import default_baseline, display_path, own_baseline
    from sim.regress.update import check_tracker_settings, update_target

    check_tracker(args.tracker)
    args.tracker_settings = parse_tracker_set(args.tracker_set)
    check_tracker_settings(args.tracker, args.tracker_settings)
    if args.workers < 1:
        raise UserError(f"--workers: expected an integer >= 1, got {args.workers}")
    if args.force and not args.update:
        raise UserError("--force only applies to --update (replacing another tracker's "
                        "baseline)")
    if args.junit:                       # checked before the suite runs, not after it
        # here: start-up of every command (loads numpy)
        from sim.io.outdir import check_output_file

        check_output_file(args.junit, "--junit")
    if args.update:
        if args.cases:
            raise UserError("--update rewrites the whole baseline; it cannot be combined with "
                            "--case")
        target, holder = update_target(args.tracker, args.baseline, args.force)
        return _update(args, target, holder)
    if args.baseline is not None:
        baseline = args.baseline
    else:
        baseline, own = default_baseline(args.tracker)
        if not own:
            print(f"note: comparing {args.tracker} against robmot's baseline "
                  f"({display_path(baseline)}); `--update` writes its own "
                  f"({display_path(own_baseline(args.tracker))})", file=sys.stderr)
    from sim.regress import regress  # here: start-up of every command (loads numpy, yaml)

    report = regress(args.tracker, suite=args.suite, baseline=baseline, cases=args.cases,
                     workers=args.workers, tracker_set=args.tracker_settings or None)
    checks = report.checks if not args.quiet else report.failed
    if checks:
        from sim.regress import format_table  # here: start-up of every command (loads numpy, yaml)

        print(format_table(checks))
    if report.baseline.tracker != args.tracker and args.baseline is not None:
        print(f"note: baseline made with tracker {report.baseline.tracker!r}, "
              f"checking {args.tracker!r}", file=sys.stderr)
    elif (report.baseline.tracker == args.tracker
          and (report.baseline.tracker_settings or {}) != (args.tracker_settings or {})):
        print(f"note: baseline made with --tracker-set {report.baseline.tracker_settings or {}}, "
              f"checking {args.tracker_settings or {}}", file=sys.stderr)
    if args.junit:
        # here: start-up of every command (loads numpy, yaml)
        from sim.regress.junit import junit_tree, write_junit

        write_junit(args.junit, junit_tree(report.checks, report.result,
                                           suite_name=report.suite.name,
                                           baseline_path=display_path(baseline),
                                           baseline_tracker=report.baseline.tracker))
    n_better = sum(c.verdict == "better" for c in report.checks)
    runs = sum(len(c.seeds) for c in report.suite.cases)
    print(f"regress [{args.tracker}] vs {display_path(baseline)}: {len(report.checks)} checks, "
          f"{len(report.failed)} regressed, {n_better} better beyond tolerance"
          f"{' (consider --update)' if n_better and report.passed else ''}; "
          f"{runs} runs in {report.result.wall:.1f} s")
    return 0 if report.passed else 1


def _update(args, baseline, holder) -> int:
    # here: start-up of every command (loads numpy, yaml)
    from sim.regress import (
        build_baseline,
        compare,
        display_path,
        format_table,
        load_suite,
        read_baseline,
        run_suite,
        write_baseline,
    )

    suite = load_suite(args.suite)
    result = run_suite(suite, args.tracker, workers=args.workers,
                       tracker_set=args.tracker_settings or None)
    try:
        old = read_baseline(baseline, suite)
    except UserError as exc:   # nothing (valid) to compare with: say so, write anyway
        print(f"note: no previous baseline to compare ({exc})", file=sys.stderr)
        old = None
    if old is not None and not args.quiet:
        print(format_table(compare(old, result)))
    write_baseline(baseline, build_baseline(suite, result, display_path(suite.path)))
    runs = sum(len(c.seeds) for c in suite.cases)
    if holder is not None and holder != args.tracker:
        print(f"note: --force: replaced tracker {holder!r}'s baseline", file=sys.stderr)
    print(f"regress --update [{args.tracker}]: wrote {display_path(baseline)} "
          f"({len(suite.cases)} cases x {len(suite.metrics)} metrics, {runs} runs in "
          f"{result.wall:.1f} s)")
    return 0
