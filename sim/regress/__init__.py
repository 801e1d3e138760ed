"""Regression testing of tracker changes: a suite of short scenario runs × seeds, a committed
baseline of their metrics with direction-aware tolerances, a table, JUnit XML.

    from sim.regress import regress
    report = regress(tracker="robmot-no-dt")        # committed suite and baseline
    report.failed, print(report.table())

`robmot regress` (sim/cli/regress.py) is the command; sim/pytest_plugin.py the pytest fixture.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from sim.base.errors import UserError
from sim.base.paths import REPO_ROOT
from sim.regress.baseline import (
    Baseline,
    Check,
    _parse,
    build_baseline,
    compare,
    read_baseline,
    write_baseline,
)
from sim.regress.suite import (
    DEFAULT_SUITE,
    DIRECTIONS,
    SUITE_DIR,
    Suite,
    SuiteResult,
    load_suite,
    run_suite,
    tracker_label,
)

DEFAULT_BASELINE = SUITE_DIR / "baseline-robmot.json"    # robmot's: what variants compare with

__all__ = ["DEFAULT_BASELINE", "DEFAULT_SUITE", "DIRECTIONS", "Report", "Suite", "SuiteResult",
           "baseline_tracker", "build_baseline", "compare", "default_baseline", "format_table",
           "load_suite", "own_baseline", "read_baseline", "regress", "run_suite",
           "tracker_slug", "write_baseline"]


@dataclass
class Report:
    suite: Suite
    baseline: Baseline
    result: SuiteResult
    checks: list[Check]

    @property
    def failed(self) -> list[Check]:
        return [c for c in self.checks if c.failed]

    @property
    def passed(self) -> bool:
        return not self.failed

    def table(self) -> str:
        return format_table(self.checks)


def tracker_slug(tracker: str) -> str:
    """The tracker's name made file-safe: every run of characters other than letters, digits,
    '.', '_' and '-' becomes one '-' (`mytrack.cvkf:make_tracker` ->
    `mytrack.cvkf-make_tracker`)."""
    slug = re.sub(r"[^A-Za-z0-9._-]+", "-", tracker).strip("-.")
    return slug or "tracker"


def own_baseline(tracker) -> Path:
    """The tracker's own baseline file: scenarios/regress/baseline-<slug>.json (what `--update`
    writes without --baseline; robmot's is baseline-robmot.json)."""
    return SUITE_DIR / f"baseline-{tracker_slug(tracker_label(tracker))}.json"


def default_baseline(tracker) -> tuple[Path, bool]:
    """(file, is_own): the tracker's own baseline when it exists, else robmot's (variants and
    new trackers are checked against what robmot does)."""
    own = own_baseline(tracker)
    if own.is_file():
        return own, True
    return DEFAULT_BASELINE, own == DEFAULT_BASELINE


def baseline_tracker(path) -> str | None:
    """The `tracker` field of a baseline file, read leniently (None when the file is missing,
    unreadable or has no such string field): decides whether --update may replace it."""
    try:
        data = _parse(Path(path))
    except UserError:
        return None
    name = data.get("tracker") if isinstance(data, dict) else None
    return name if isinstance(name, str) else None


def regress(tracker="robmot", *, suite=None, baseline=None, cases=(), workers: int = 1,
            tracker_set: dict | None = None) -> Report:
    """Validate the baseline against the suite first (a bad file fails before any run), then
    run the suite and compare. baseline None: the tracker's own file when it exists, else
    robmot's (default_baseline)."""
    full = load_suite(suite)
    b = read_baseline(baseline if baseline is not None else default_baseline(tracker)[0], full)
    s = full.select(cases)
    if cases:
        b = Baseline(b.path, b.tracker, tuple(e for e in b.expected if e.case in cases),
                     b.tracker_settings)
    result = run_suite(s, tracker, workers=workers, tracker_set=tracker_set)
    return Report(s, b, result, compare(b, result))


def display_path(p) -> str:
    """Repository-relative when inside the repository (never this machine's absolute path)."""
    p = Path(p)
    try:
        return p.resolve().relative_to(REPO_ROOT).as_posix()
    except ValueError:
        return str(p)


def _fmt(v) -> str:
    if v is None:
        return "-"
    if float(v).is_integer() and abs(v) >= 1:
        return f"{v:.0f}"
    return f"{v:.4f}"


def _fmt_diff(c: Check) -> str:
    if c.diff is None:
        return "-"
    if not c.paired:
        return f"{c.diff:+.4g} (means)"
    return f"{c.diff:+.4g}" + ("" if c.half is None else f" ± {c.half:.2g}")


def drift_beside_coverage(checks: list[Check]) -> list[Check]:
    """Within each case, drift_coverage right after the case's first drift metric: a drift is
    an average over the hidden frames a track covers, and means little without that share."""
    out: list[Check] = []
    cov = {c.case: c for c in checks if c.metric == "drift_coverage"}
    placed = set()
    for c in checks:
        if c.metric == "drift_coverage" and c.case in placed:
            continue
        out.append(c)
        if c.metric.startswith("drift_") and c.metric != "drift_coverage" and c.case in cov \
                and c.case not in placed:
            out.append(cov[c.case])
            placed.add(c.case)
        elif c.metric == "drift_coverage":
            placed.add(c.case)
    return out


def format_table(checks: list[Check]) -> str:
    """scenario | metric | baseline | now (means over seeds) | now - baseline paired by seed:
    mean ± 95 % t half-width | noise (the smallest change that counts) | seeds worse by more
    than the noise | verdict | rule (paired, with the condition that decided a REGRESSED or
    better: every seed, 95% CI, or the mean beyond the seed-spread tolerance; or unpaired
    with the reason and the tolerance on the mean that was applied instead)."""
    rows = [("scenario", "metric", "baseline", "now", "now-baseline (95% CI)", "noise",
             "worse", "verdict", "rule")]
    for c in drift_beside_coverage(checks):
        if c.baseline is None or c.now is None:
            noise, worse, rule = "-", "-", "-"
        elif c.paired:
            noise, worse, rule = f"{c.allowed:.4g}", f"{c.n_worse}/{c.n_pairs}", "paired"
            if c.why == "seeds":
                rule += ": every seed"
            elif c.why == "ci":
                rule += ": 95% CI"
            elif c.why == "mean":
                sign = "-" if (c.verdict == "REGRESSED") == (c.direction == "higher_better") \
                    else "+"
                rule += f": mean beyond {sign}{c.tolerance:.4g}"
        else:
            sign = "-" if c.direction == "higher_better" else "+"
            noise, worse = "-", "-"
            rule = f"unpaired ({c.unpaired}): mean may move {sign}{c.allowed:.4g}"
        rows.append((c.case, c.metric, _fmt(c.baseline), _fmt(c.now), _fmt_diff(c), noise,
                     worse, c.verdict, rule))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    right = (False, False, True, True, True, True, True, False, False)

    def line(r):
        return "  ".join(x.rjust(w) if rt else x.ljust(w)
                         for x, w, rt in zip(r, widths, right, strict=False)).rstrip()

    sep = "  ".join("-" * w for w in widths)
    return "\n".join([line(rows[0]), sep] + [line(r) for r in rows[1:]])
