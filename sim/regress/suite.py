"""The regression suite: which scenarios, which seeds, which metrics, and running it.

A suite file (scenarios/regress/suite.yaml) lists short scenario runs and the metrics to keep:

    name: robmot-regress
    seeds: [0, 1, 2, 3, 4]            # every case runs once per seed (a case may set its own)
    cases:
      - {name: ghost_storm, scenario: ghost_storm, duration: 20.0, set: [noise.clutter_rate=5]}
    tolerance: {k_se: 2.0}             # see sim.regress.baseline.derive_tolerance
    units: {rates: percent}            # HOTA, MOTA, ... floors in percentage points
    metrics:
      HOTA: {floor_abs: 1.0, rel: 0.0}

`scenario` is a name in scenarios/ or a path relative to the suite file. Each run is
`load_scenario(scenario, [duration=..., seed=..., *set])` tracked by the tracker under test, so
the scenario file's own detector preset is kept and `--tracker` picks the variant. Runs are
independent and collected in suite order, so the numbers do not depend on `workers`.
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from sim.base.errors import ConfigError, UserError
from sim.base.fields import Fields
from sim.base.paths import REPO_ROOT
from sim.base.pool import worker_pool
from sim.io.files import safe_load
from sim.run.runner import run_scenario
from sim.run.scenario import load_scenario

SUITE_DIR = REPO_ROOT / "scenarios" / "regress"
DEFAULT_SUITE = SUITE_DIR / "suite.yaml"

# Metrics a baseline may hold, and which way is better. Truth-only counts (hidden_frames,
# n_occlusion_episodes, PT) say nothing about the tracker, so they are not listed.
DIRECTIONS: dict[str, str] = {
    **dict.fromkeys(("HOTA", "DetA", "AssA", "DetRe", "DetPr", "LocA", "MOTA", "MOTP", "IDF1",
                     "IDP", "IDR", "MT", "TP", "reid_rate", "drift_coverage"), "higher_better"),
    **dict.fromkeys(("IDSW", "ML", "FP", "FN", "Frag", "MOTP_m", "drift_mean_m", "drift_max_m",
                     "drift_at_reappearance_m", "ghost_tracks_confirmed", "ghost_frames_reported",
                     "confirm_latency_frames", "legit_never_confirmed"), "lower_better"),
}

_TOP = ("name", "description", "units", "seeds", "cases", "tolerance", "metrics")
_CASE = ("name", "scenario", "duration", "seeds", "set")


@dataclass(frozen=True)
class MetricRule:
    name: str
    direction: str        # higher_better | lower_better
    floor_abs: float      # smallest absolute tolerance, in the metric's unit
    rel: float            # relative tolerance, a fraction of |baseline value|


@dataclass(frozen=True)
class Case:
    name: str                   # the id in the baseline and the report
    scenario: str               # name in scenarios/ or a resolved path
    duration: float             # [s]
    seeds: tuple[int, ...]
    overrides: tuple[str, ...]  # extra --set overrides

    def run_overrides(self, seed: int) -> list[str]:
        return [f"duration={self.duration!r}", f"seed={seed}", *self.overrides]


@dataclass(frozen=True)
class Suite:
    name: str
    path: Path
    cases: tuple[Case, ...]
    metrics: tuple[MetricRule, ...]
    k_se: float                 # tolerance = max(floor_abs, k_se * std / sqrt(n), rel * |v|)

    def case(self, name: str) -> Case:
        return next(c for c in self.cases if c.name == name)

    def select(self, names) -> Suite:
        """The same suite restricted to some cases (`robmot regress --case NAME`)."""
        if not names:
            return self
        known = [c.name for c in self.cases]
        for n in names:
            if n not in known:
                raise ConfigError(str(self.path), "cases", f"a case of this suite for --case "
                                  f"(one of: {', '.join(known)})", n)
        return Suite(self.name, self.path, tuple(c for c in self.cases if c.name in names),
                     self.metrics, self.k_se)


def load_suite(path=None) -> Suite:
    path = Path(path) if path is not None else DEFAULT_SUITE
    where = str(path)
    try:
        data = safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(where, "<file>", "an existing suite file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(where, "<file>", f"a readable text file ({exc})") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f"line {mark.line + 1}" if mark is not None else "<file>"
        raise ConfigError(where, f"<YAML {line}>", "valid YAML") from None
    f = Fields(data, where, "", _TOP)
    seeds = _seeds(f, "seeds")
    cases = tuple(_case(Fields(c, where, f"cases[{i}]", _CASE), seeds, path.parent)
                  for i, c in enumerate(f.items("cases")))
    if not cases:
        raise f.error("cases", "at least one case")
    names = [c.name for c in cases]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise f.error("cases", "unique case names", dup[0])
    tol = f.sub("tolerance", ("k_se",), default={})
    metrics = f.mapping("metrics")
    if not metrics:
        raise f.error("metrics", "at least one metric")
    # floor_abs is in the metric's unit: the file's `units` (absent: a suite written when
    # rates were fractions, its rates' floors converted to percentage points)
    from sim.metrics.units import UNITS  # start-up: loads numpy, scipy, numba

    units = f.raw("units", None)
    if units is not None and units != UNITS:
        raise f.error("units", repr(UNITS), units)
    rules = tuple(_rule(Fields(v, where, f"metrics.{k}", ("floor_abs", "rel")), k, where,
                        units)
                  for k, v in metrics.items())
    return Suite(name=f.string("name"), path=path, cases=cases, metrics=rules,
                 k_se=tol.number("k_se", 2.0, lo=0))


def _seeds(f: Fields, key: str, default=None) -> tuple[int, ...]:
    v = f.raw(key, list(default)) if default is not None else f.raw(key)
    ok = (isinstance(v, list) and v and all(isinstance(s, int) and not isinstance(s, bool)
                                            and s >= 0 for s in v) and len(set(v)) == len(v))
    if not ok:
        raise f.error(key, "a non-empty list of distinct integer seeds >= 0", v)
    return tuple(v)


def _case(f: Fields, seeds, base: Path) -> Case:
    scen = f.string("scenario")
    p = Path(scen)
    if p.suffix in (".yaml", ".yml") or len(p.parts) > 1:
        scen = str(p if p.is_absolute() else base / p)
    sets = f.items("set", [])
    if not all(isinstance(s, str) and "=" in s for s in sets):
        raise f.error("set", "a list of 'key=value' overrides", sets)
    return Case(name=f.string("name"), scenario=scen, duration=f.number("duration", gt=0),
                seeds=_seeds(f, "seeds", seeds), overrides=tuple(sets))


def _rule(f: Fields, name: str, where: str, units=None) -> MetricRule:
    from sim.metrics.units import read_flat  # start-up: loads numpy, scipy, numba

    if name not in DIRECTIONS:
        raise ConfigError(where, f"metrics.{name}",
                          f"a known metric (one of: {', '.join(sorted(DIRECTIONS))})")
    floor = read_flat({name: f.number("floor_abs", 0.0, lo=0)}, units)[name]
    return MetricRule(name, DIRECTIONS[name], floor, f.number("rel", 0.0, lo=0))


# --------------------------------------------------------------------------------------------
# running it
# --------------------------------------------------------------------------------------------
@dataclass
class SuiteResult:
    tracker: str
    # case name -> seed -> the run's metrics summary (plain floats/ints/None; rates in percent)
    summaries: dict[str, dict[int, dict]] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)   # case name -> summed run time [s]
    wall: float = 0.0                                          # [s]
    tracker_settings: dict = field(default_factory=dict)       # a plugin's settings (tracker_set)

    def values(self, case: str, metric: str) -> list:
        return [self.summaries[case][s].get(metric) for s in sorted(self.summaries[case])]


def _run_one(scenario: str, overrides: list[str], tracker,
             tracker_set: dict | None = None) -> tuple[dict, float]:
    """One scenario × seed run -> (summary, seconds). Top level: a pool pickles it."""
    t0 = time.perf_counter()
    scen = load_scenario(scenario, overrides)
    result = run_scenario(scen, tracker=tracker_for(tracker, scen), tracker_set=tracker_set)
    summary = result.metrics.get("summary")
    if summary is None:
        raise UserError(f"{scenario}: the run produced no metrics summary "
                        f"({result.metrics.get('note', 'sim.metrics missing?')})")
    from sim.metrics.units import read_flat  # start-up: loads numpy, scipy, numba

    # rates in percent, as the baseline holds them (sim.metrics.units)
    return read_flat(_plain_summary(summary), None), time.perf_counter() - t0


def _plain_summary(s: dict) -> dict:
    out = {}
    for k, v in s.items():
        if isinstance(v, bool) or v is None or isinstance(v, str):
            out[k] = v
        elif isinstance(v, (int, float)) or hasattr(v, "item"):
            v = v.item() if hasattr(v, "item") else v
            out[k] = None if isinstance(v, float) and not math.isfinite(v) else v
    return out


def run_suite(suite: Suite, tracker="robmot", workers: int = 1,
              tracker_set: dict | None = None) -> SuiteResult:
    """Run every case × seed with `tracker` (a tracker name, or, in-process only, a factory
    accepted by sim.run.runner.run_scenario) and, for a tracker not of RobMOT's kind, its settings
    `tracker_set` (its factory's keyword arguments)."""
    jobs = [(c.name, s, c.scenario, c.run_overrides(s)) for c in suite.cases for s in c.seeds]
    name = tracker_label(tracker)
    res = SuiteResult(tracker=name, tracker_settings=dict(tracker_set or {}))
    t0 = time.perf_counter()
    if workers > 1 and isinstance(tracker, str) and len(jobs) > 2:
        # the first run here compiles the numba kernels once (a cold cache costs ~25 s);
        # forked workers inherit them instead of each compiling its own
        outs = [_run_one(jobs[0][2], jobs[0][3], tracker, tracker_set)] + \
            _pool_map(jobs[1:], tracker, workers, tracker_set)
    else:
        outs = [_run_one(scen, ov, tracker, tracker_set) for _, _, scen, ov in jobs]
    for (case, seed, _, _), (summary, sec) in zip(jobs, outs, strict=False):
        res.summaries.setdefault(case, {})[seed] = summary
        res.seconds[case] = res.seconds.get(case, 0.0) + sec
    res.wall = time.perf_counter() - t0
    return res


def tracker_label(tracker) -> str:
    if isinstance(tracker, str):
        return tracker
    return getattr(tracker, "name", None) or getattr(tracker, "__name__", type(tracker).__name__)


def tracker_for(tracker, scenario):
    """What run_scenario takes, for one run: a name or a factory as is (run_scenario calls a
    factory with its settings, a new tracker per run: trackers keep state); an object with
    step is used as is (so it must be used for one run only)."""
    if tracker is None or isinstance(tracker, str) or callable(tracker) or \
            callable(getattr(tracker, "step", None)):
        return tracker
    raise TypeError(f"tracker must be a tracker name, a factory (called with its settings as "
                    f"keyword arguments) or an object with step(frame, ego_pose); got {tracker!r}")


def _pool_map(jobs, tracker: str, workers: int, tracker_set: dict | None = None):
    # fork: children inherit trackers registered in this process and the loaded numba kernels
    workers = max(1, min(workers, len(jobs), os.cpu_count() or 1))
    with worker_pool(workers) as pool:
        futs = [pool.submit(_run_one, scen, ov, tracker, tracker_set) for _, _, scen, ov in jobs]
        return [f.result() for f in futs]
