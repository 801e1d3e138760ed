"""The committed baseline: per case and metric, the mean over seeds, its direction, a tolerance.

    {"format": "robmot-regress-baseline/1", "tracker": "robmot", "suite": "...",
     "aggregate": "mean over seeds", "tolerance_rule": "...",
     "cases": {"ghost_storm": {"scenario": "ghost_storm", "duration": 20.0, "seeds": [0, 1],
        "metrics": {"HOTA": {"value": 0.6, "direction": "higher_better",
                             "tolerance": {"abs": 0.05, "rel": 0.0},
                             "std": 0.1, "n": 5, "per_seed": [...]}}}}}

Comparison (direction-aware): with allowed = max(abs, rel * |value|), a higher_better metric
regresses when now < value - allowed, a lower_better one when now > value + allowed; any gain
passes ("better" when it exceeds the tolerance, a hint to --update). A metric undefined in the
baseline (e.g. reid_rate with no eligible occlusion) is not checked; one defined in the baseline
but undefined now regresses (the tracker lost what made it measurable).

Tolerances are set by `--update` from the seed-to-seed spread (derive_tolerance): runs are
deterministic, so the same tracker reproduces the baseline exactly; the tolerance is what a
change may move the mean before it counts, and a change smaller than two standard errors of the
mean over seeds is indistinguishable from having drawn other seeds.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from sim.errors import ConfigError
from sim.io.files import safe_load, write_atomic
from sim.regress.suite import DIRECTIONS, Suite, SuiteResult

FORMAT = "robmot-regress-baseline/1"
DIGITS = 6          # values are rounded in the file for readable diffs (tolerances are >> 1e-6)


# --------------------------------------------------------------------------------------------
# building (robmot regress --update)
# --------------------------------------------------------------------------------------------
def derive_tolerance(values: list, floor_abs: float, rel: float,
                     k_se: float) -> tuple[dict, float]:
    """({abs, rel}, std): abs = max(floor_abs, k_se * std / sqrt(n)) over the defined values."""
    v = np.array([x for x in values if x is not None], dtype=np.float64)
    std = float(v.std(ddof=1)) if v.size > 1 else 0.0
    se = std / math.sqrt(v.size) if v.size else 0.0
    return {"abs": _r(max(floor_abs, k_se * se)), "rel": _r(rel)}, std


def _how(tol: dict, floor_abs: float, k_se: float) -> str:
    spread = tol["abs"] > floor_abs
    return (f"abs = {k_se:g} * std / sqrt(n) (above the floor {floor_abs:g})" if spread
            else f"abs = floor_abs {floor_abs:g} (spread over seeds is smaller)") + (
            f"; rel {tol['rel']:g}" if tol["rel"] else "")


def build_baseline(suite: Suite, result: SuiteResult, suite_label: str) -> dict:
    rule_text = (f"allowed change in the bad direction = max(abs, rel * |value|); abs = "
                 f"max(floor_abs, {suite.k_se:g} * std_over_seeds / sqrt(n_seeds)) "
                 f"(std with ddof=1; floor_abs and rel per metric from the suite file); "
                 f"set by `robmot regress --update`")
    cases = {}
    for case in suite.cases:
        metrics = {}
        for m in suite.metrics:
            vals = result.values(case.name, m.name)
            defined = [x for x in vals if x is not None]
            tol, std = derive_tolerance(vals, m.floor_abs, m.rel, suite.k_se)
            metrics[m.name] = {
                "value": _r(float(np.mean(defined))) if defined else None,
                "direction": m.direction,
                "tolerance": tol,
                "how": _how(tol, m.floor_abs, suite.k_se),
                "std": _r(std),
                "n": len(defined),
                "per_seed": [None if x is None else _r(x) for x in vals],
            }
        cases[case.name] = {"scenario": _rel_scenario(case.scenario), "duration": case.duration,
                            "seeds": list(case.seeds), "set": list(case.overrides),
                            "metrics": metrics}
    return {"format": FORMAT, "tracker": result.tracker, "suite": suite_label,
            "aggregate": "mean over seeds (seeds where the metric is undefined are left out)",
            "tolerance_rule": rule_text, "cases": cases}


def _r(x):
    return None if x is None else round(float(x), DIGITS)


def _rel_scenario(scen: str) -> str:
    from sim.scenario import REPO_ROOT

    p = Path(scen)
    try:
        return p.resolve().relative_to(REPO_ROOT).as_posix() if p.is_absolute() else scen
    except ValueError:
        return scen


def write_baseline(path, data: dict) -> None:
    """Atomic: a temporary file in the same folder, then rename (never half a baseline)."""
    path = Path(path)
    if path.suffix in (".yaml", ".yml"):
        text = yaml.safe_dump(data, sort_keys=False, width=100)
    else:
        text = _json(data) + "\n"
    write_atomic(path, text)


def _json(x, indent: str = "") -> str:
    """Indented JSON with lists of numbers and small flat mappings on one line."""
    inner = indent + "  "
    flat = isinstance(x, dict) and len(x) <= 3 and not any(isinstance(v, (dict, list))
                                                           for v in x.values())
    if isinstance(x, dict) and x and not flat:
        items = [f"{inner}{json.dumps(str(k))}: {_json(v, inner)}" for k, v in x.items()]
        return "{\n" + ",\n".join(items) + f"\n{indent}}}"
    if isinstance(x, list) and any(isinstance(v, (dict, list)) for v in x):
        return "[\n" + ",\n".join(inner + _json(v, inner) for v in x) + f"\n{indent}]"
    return json.dumps(x, allow_nan=False, separators=(", ", ": "))


# --------------------------------------------------------------------------------------------
# reading and validating
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Expected:
    case: str
    metric: str
    value: float | None
    direction: str
    tol_abs: float
    tol_rel: float

    def allowed(self) -> float:
        return max(self.tol_abs, self.tol_rel * abs(self.value or 0.0))


@dataclass(frozen=True)
class Baseline:
    path: str
    tracker: str
    expected: tuple[Expected, ...]


def read_baseline(path, suite: Suite) -> Baseline:
    """Load and validate against the suite; any problem is ONE ConfigError naming the file
    and the field (exit code 2 from the CLI)."""
    where = str(path)
    data = _parse(Path(path))
    top = _Map(data, where, "")
    top.keys_ok(("format", "tracker", "suite", "aggregate", "tolerance_rule", "cases"))
    fmt = top.get("format", str)
    if fmt != FORMAT:
        raise ConfigError(where, "format", repr(FORMAT), fmt)
    tracker = top.get("tracker", str)
    cases = top.sub("cases")
    suite_cases = {c.name: c for c in suite.cases}
    for name in cases.d:
        if name not in suite_cases:
            raise ConfigError(where, f"cases.{name}", "a case of the suite "
                              f"{suite.path} (one of: {', '.join(suite_cases)})")
    expected = []
    for case in suite.cases:
        if case.name not in cases.d:
            raise ConfigError(where, f"cases.{case.name}", "a baseline for this suite case "
                              "(run `robmot regress --update` after changing the suite)")
        expected += _case(cases.sub(case.name), case, suite, where)
    return Baseline(where, tracker, tuple(expected))


def _parse(path: Path):
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(str(path), "<file>", "an existing baseline file (write one with "
                          "`robmot regress --update`)") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), "<file>", f"a readable text file ({exc})") from None
    if path.suffix in (".yaml", ".yml"):
        try:
            return safe_load(text)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            line = f"line {mark.line + 1}" if mark is not None else "<file>"
            raise ConfigError(str(path), f"<YAML {line}>",
                              f"valid YAML ({getattr(exc, 'problem', None) or exc})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(str(path), f"<JSON line {exc.lineno}>",
                          f"valid JSON ({exc.msg}; .yaml/.yml files are read as YAML)") from None


def _case(m: "_Map", case, suite: Suite, where: str) -> list[Expected]:
    m.keys_ok(("scenario", "duration", "seeds", "set", "metrics"))
    # a baseline made for other runs than the suite's is stale, not comparable
    seeds = m.get("seeds", list)
    if seeds != list(case.seeds):
        raise ConfigError(where, m.name("seeds"), f"the suite's seeds {list(case.seeds)} "
                          "(the suite changed: run `robmot regress --update`)", seeds)
    dur = m.get("duration", (int, float))
    if float(dur) != case.duration:
        raise ConfigError(where, m.name("duration"), f"the suite's duration {case.duration} "
                          "(the suite changed: run `robmot regress --update`)", dur)
    sets = m.get("set", list, default=[])
    if sets != list(case.overrides):
        raise ConfigError(where, m.name("set"), f"the suite's overrides {list(case.overrides)} "
                          "(the suite changed: run `robmot regress --update`)", sets)
    metrics = m.sub("metrics")
    rules = {r.name: r for r in suite.metrics}
    for k in metrics.d:
        if k not in DIRECTIONS:
            raise ConfigError(where, metrics.name(k), f"a known metric (one of: "
                              f"{', '.join(sorted(DIRECTIONS))})")
        if k not in rules:
            raise ConfigError(where, metrics.name(k), "a metric listed in the suite's metrics "
                              f"({', '.join(rules)})")
    out = []
    for r in suite.metrics:
        if r.name not in metrics.d:
            raise ConfigError(where, metrics.name(r.name), "a baseline entry for this suite "
                              "metric (run `robmot regress --update`)")
        out.append(_metric(metrics.sub(r.name), case.name, r.name, where))
    return out


def _metric(m: "_Map", case: str, metric: str, where: str) -> Expected:
    m.keys_ok(("value", "direction", "tolerance", "std", "n", "per_seed", "how"))
    value = m.get("value", (int, float), nullable=True)
    direction = m.get("direction", str)
    if direction != DIRECTIONS[metric]:
        raise ConfigError(where, m.name("direction"), f"{DIRECTIONS[metric]!r} ({metric} is "
                          f"{DIRECTIONS[metric].replace('_', ' ')})", direction)
    tol = m.sub("tolerance")
    tol.keys_ok(("abs", "rel"))
    if not tol.d:
        raise ConfigError(where, m.name("tolerance"), "abs and/or rel (numbers >= 0)", {})
    t_abs = tol.get("abs", (int, float), default=0.0, nonneg=True)
    t_rel = tol.get("rel", (int, float), default=0.0, nonneg=True)
    # a tolerance past the metric's own scale (1e308) would disable its check
    most = 10 * max(abs(value or 0.0), 1.0)
    if t_abs > most:
        raise ConfigError(where, tol.name("abs"), f"a tolerance that can still fail (<= 10 x "
                          f"max(|value|, 1) = {most:g})", t_abs)
    if t_rel > 1:
        raise ConfigError(where, tol.name("rel"), "a relative tolerance <= 1", t_rel)
    m.get("std", (int, float), default=0.0, nonneg=True)   # informative, but typed
    n = m.get("n", (int, float), default=0, nonneg=True)
    if n != int(n):
        raise ConfigError(where, m.name("n"), "an integer count of seeds", n)
    m.get("per_seed", list, default=[])
    return Expected(case, metric, None if value is None else float(value), direction,
                    float(t_abs), float(t_rel))


class _Map:
    """One mapping of the baseline file; every error names the file and the dotted field."""

    _NAMES = {str: "a string", list: "a list", dict: "a mapping", (int, float): "a number"}

    def __init__(self, d, where: str, path: str):
        if not isinstance(d, dict):
            from sim.fields import _type_name

            raise ConfigError(where, path or "<top level>", "a mapping", _type_name(d))
        self.d, self.where, self.path = d, where, path

    def name(self, key) -> str:
        return f"{self.path}.{key}" if self.path else str(key)

    def keys_ok(self, known) -> None:
        for k in self.d:
            if k not in known:
                raise ConfigError(self.where, self.name(k),
                                  f"a known field (one of: {', '.join(known)})")

    def get(self, key, typ, *, default=..., nullable=False, nonneg=False):
        if key not in self.d:
            if default is ...:
                raise ConfigError(self.where, self.name(key), f"{self._NAMES[typ]} "
                                  "(required field is missing)")
            return default
        v = self.d[key]
        if v is None and nullable:
            return None
        bad = (not isinstance(v, typ) or isinstance(v, bool)
               or (typ == (int, float) and not math.isfinite(v)))
        if bad:
            what = self._NAMES[typ] + (" or null" if nullable else "")
            raise ConfigError(self.where, self.name(key), what, v)
        if nonneg and v < 0:
            raise ConfigError(self.where, self.name(key), "a number >= 0", v)
        return v

    def sub(self, key) -> "_Map":
        if key not in self.d:
            raise ConfigError(self.where, self.name(key), "a mapping (required field is missing)")
        return _Map(self.d[key], self.where, self.name(key))


# --------------------------------------------------------------------------------------------
# comparing
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Check:
    case: str
    metric: str
    baseline: float | None
    now: float | None
    direction: str
    allowed: float            # the tolerance in the metric's unit
    verdict: str              # ok | better | REGRESSED | n/a

    @property
    def failed(self) -> bool:
        return self.verdict == "REGRESSED"

    def message(self) -> str:
        if self.now is None:
            return (f"{self.case} {self.metric}: undefined now (no samples), baseline "
                    f"{self.baseline:.6g}")
        sign = "-" if self.direction == "higher_better" else "+"
        return (f"{self.case} {self.metric}: {self.now:.6g} vs baseline {self.baseline:.6g} "
                f"(tolerance {sign}{self.allowed:.6g}, {self.direction.replace('_', ' ')})")


def compare(baseline: Baseline, result: SuiteResult) -> list[Check]:
    checks = []
    for e in baseline.expected:
        vals = [v for v in result.values(e.case, e.metric) if v is not None]
        now = float(np.mean(vals)) if vals else None
        checks.append(Check(e.case, e.metric, e.value, now, e.direction, e.allowed(),
                            verdict(e, now)))
    return checks


def verdict(e: Expected, now: float | None) -> str:
    if e.value is None:
        return "n/a"
    if now is None:
        return "REGRESSED"
    now = _r(now)  # on the file's precision: a rerun of the baseline's tracker gives gain 0
    gain = (now - e.value) if e.direction == "higher_better" else (e.value - now)
    gain = round(gain, DIGITS + 3)   # drop float noise of the subtraction
    if gain < -e.allowed():
        return "REGRESSED"
    return "better" if gain > e.allowed() else "ok"
