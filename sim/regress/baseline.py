"""The committed baseline: per case and metric, the mean over seeds, its per-seed values, its
direction and a tolerance.

    {"format": "robmot-regress-baseline/2", "units": {"rates": "percent"},
     "tracker": "robmot", "suite": "...", "aggregate": "mean over seeds", "tolerance_rule": "...",
     "cases": {"ghost_storm": {"scenario": "ghost_storm", "duration": 20.0, "seeds": [0, 1],
        "metrics": {"HOTA": {"value": 60.0, "direction": "higher_better",
                             "tolerance": {"abs": 5.0, "rel": 0.0},
                             "std": 10.0, "n": 5, "per_seed": [...]}}}}}

Rates (HOTA, MOTA, IDF1, reid_rate, ...) are in percent, 0-100, and so are their `value`,
`per_seed`, `std` and `tolerance.abs` (percentage points); `rel` is a share of |value| in any
unit. A baseline of format robmot-regress-baseline/1 (no `units`) was written when rates were
fractions: read_baseline converts its rates' value, per_seed, std and tolerance.abs (an abs of
0.02 there is 2 points here), so an old baseline still gives the same verdicts.

Comparison: paired by seed. Runs are deterministic and a seed fixes the truth and the sensor
noise, so the baseline's run of seed i and today's run of seed i saw the same detections; the
seed-to-seed spread cancels in the difference. Per seed i where both sides have the metric,
the gain g_i = now_i - baseline_i (higher_better) or baseline_i - now_i (lower_better), on the
file's precision, and the metric's noise nu = max(floor_abs, rel * |value|) (floor_abs and rel
from the suite file: the smallest change that counts). A metric REGRESSES when

  1. every paired seed lost more than the noise (all g_i < -nu: the sign condition; with 5
     seeds all of one sign happens by chance with probability 1/32), or
  2. the mean loss is beyond the noise and the 95 % Student-t interval of the mean gain lies
     below zero (mean(g) < -nu and mean(g) + t_{0.975,n-1} * s_g / sqrt(n) < 0, n >= 2), or
  3. the mean over seeds lost more than the unpaired tolerance `allowed` (below): a loss
     larger than the seed-to-seed spread allows. The t-interval of 2. is wide when one seed's
     difference is extreme (drift, ghost counts are heavy-tailed); 3. keeps such a change,
     e.g. drift up by metres on four seeds of five, failing as it did before pairing, so the
     paired rule only adds sensitivity, never removes it.

It is `better` (a hint to --update) under the mirrored condition, otherwise ok: seed noise
alone (gains of both signs, mean within the noise) passes, and the same tracker (all g_i = 0)
passes. A metric undefined in the baseline (e.g. reid_rate with no eligible occlusion) is not
checked (n/a); one defined in the baseline but undefined now on every seed regresses (the
tracker lost what made it measurable).

Where pairing is impossible (a baseline without `per_seed`, a result for other seeds than the
baseline's, no seed with the metric on both sides) the row says so and falls back to the
unpaired rule on the means: with allowed = max(abs, rel * |value|), a higher_better metric
regresses when now < value - allowed, a lower_better one when now > value + allowed; `abs` is
set by `--update` from the seed-to-seed spread (derive_tolerance: max(floor_abs, k_se * std /
sqrt(n)), two standard errors of the mean over seeds by default).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import yaml

from sim.base.errors import ConfigError
from sim.base.fields import _type_name
from sim.base.paths import REPO_ROOT
from sim.io.files import safe_load, write_atomic
from sim.regress.suite import DIRECTIONS, Case, MetricRule, Suite, SuiteResult
from sim.report.stats import mean_ci

FORMAT = "robmot-regress-baseline/2"     # /2: rates in percent, the `units` field
OLD_FORMATS = ("robmot-regress-baseline/1",)    # rates as fractions: converted on read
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


def rule_text_for(suite: Suite) -> str:
    return ("paired by seed: per seed with the metric on both sides, gain g = now - baseline "
            "(higher_better) or baseline - now (lower_better); noise = max(floor_abs, rel * "
            "|value|) (floor_abs and rel per metric from the suite file); REGRESSED when every "
            "paired seed has g < -noise, or when mean(g) < -noise and the 95 % Student-t "
            "interval of mean(g) over the seeds lies below 0, or when the mean over seeds "
            "lost more than allowed (below); better when mirrored; else ok. "
            "Without per-seed pairing (no per_seed, other seeds) only that last rule: the "
            "mean over seeds may move by allowed = max(abs, rel * |value|) in the bad "
            "direction, abs = "
            f"max(floor_abs, {suite.k_se:g} * std_over_seeds / sqrt(n_seeds)) (std with "
            "ddof=1); set by `robmot regress --update`")


def build_baseline(suite: Suite, result: SuiteResult, suite_label: str) -> dict:
    rule_text = rule_text_for(suite)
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
    own = {"tracker_settings": dict(result.tracker_settings)} if result.tracker_settings else {}
    from sim.metrics.units import UNITS  # start-up: loads numpy, scipy, numba

    return {"format": FORMAT, "units": dict(UNITS), "tracker": result.tracker, **own,
            "suite": suite_label,
            "aggregate": "mean over seeds (seeds where the metric is undefined are left out)",
            "tolerance_rule": rule_text, "cases": cases}


def _r(x):
    return None if x is None else round(float(x), DIGITS)


def _rel_scenario(scen: str) -> str:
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
    floor_abs: float = 0.0                      # the suite's floor_abs of this metric
    seeds: tuple[int, ...] = ()                 # the case's seeds, in the order of per_seed
    per_seed: tuple[float | None, ...] | None = None   # None: the file has no per_seed

    def allowed(self) -> float:
        """The unpaired rule's tolerance on the mean (seed spread included)."""
        return max(self.tol_abs, self.tol_rel * abs(self.value or 0.0))

    def noise(self) -> float:
        """The paired rule's smallest change that counts, per seed and on the mean."""
        return max(self.floor_abs, self.tol_rel * abs(self.value or 0.0))


@dataclass(frozen=True)
class Baseline:
    path: str
    tracker: str
    expected: tuple[Expected, ...]
    tracker_settings: dict | None = None   # a plugin's --tracker-set, when it had any


def read_baseline(path, suite: Suite) -> Baseline:
    """Load and validate against the suite; any problem is ONE ConfigError naming the file
    and the field (exit code 2 from the CLI)."""
    where = str(path)
    data = _parse(Path(path))
    top = _Map(data, where, "")
    top.keys_ok(("format", "units", "tracker", "tracker_settings", "suite", "aggregate",
                 "tolerance_rule", "cases"))
    fmt = top.get("format", str)
    if fmt != FORMAT and fmt not in OLD_FORMATS:
        raise ConfigError(where, "format", repr(FORMAT), fmt)
    from sim.metrics.units import UNITS  # start-up: loads numpy, scipy, numba

    units = top.d.get("units")
    if fmt == FORMAT and units != UNITS:
        raise ConfigError(where, "units", repr(UNITS), units)
    if fmt in OLD_FORMATS and units is not None:
        raise ConfigError(where, "units", f"no units field in a {fmt} baseline (rates as "
                          "fractions)", units)
    tracker = top.get("tracker", str)
    settings = top.d.get("tracker_settings")
    if settings is not None and not (isinstance(settings, dict) and all(
            isinstance(k, str) and not isinstance(v, (dict, list)) for k, v in settings.items())):
        raise ConfigError(where, "tracker_settings", "a mapping of setting: scalar value",
                          settings)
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
        expected += _case(cases.sub(case.name), case, suite, where, units)
    return Baseline(where, tracker, tuple(expected), dict(settings) if settings else None)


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


def _case(m: _Map, case, suite: Suite, where: str, units=None) -> list[Expected]:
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
        out.append(_metric(metrics.sub(r.name), case, r, where, units))
    return out


def _metric(m: _Map, case: Case, rule: MetricRule, where: str, units=None) -> Expected:
    metric = rule.name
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
    per_seed = m.get("per_seed", list, default=None)
    if per_seed is not None:
        per_seed = _per_seed(m, per_seed, case.seeds, value, where)
    from sim.metrics.units import UNITS, is_rate, to_percent  # start-up: loads numpy, scipy, numba

    if units != UNITS and is_rate(metric):     # an old (/1) baseline: fractions to percent
        value, t_abs = _r(to_percent(value)), _r(to_percent(t_abs))
        per_seed = None if per_seed is None else tuple(_r(to_percent(v)) for v in per_seed)
    return Expected(case.name, metric, None if value is None else float(value), direction,
                    float(t_abs), float(t_rel), rule.floor_abs, tuple(case.seeds), per_seed)


def _per_seed(m: _Map, vals: list, seeds, value, where: str) -> tuple:
    """One value (or null) per seed of the case, whose mean is `value`: the paired rule
    compares these, so a hand edit of `value` alone would otherwise be silently ignored."""
    field_ = m.name("per_seed")
    if len(vals) != len(seeds):
        raise ConfigError(where, field_, f"one value per seed of the case ({len(seeds)})",
                          f"{len(vals)} values")
    for v in vals:
        if v is not None and (not isinstance(v, (int, float)) or isinstance(v, bool)
                              or not math.isfinite(v)):
            raise ConfigError(where, field_, "numbers or null, one per seed", v)
    defined = [float(v) for v in vals if v is not None]
    mean = math.fsum(defined) / len(defined) if defined else None
    if (mean is None) != (value is None) or (
            mean is not None and abs(mean - value) > 1e-5 * max(1.0, abs(mean))):
        shown = "null" if mean is None else f"{mean:.6g}"
        raise ConfigError(where, m.name("value"), f"the mean of per_seed ({shown}; edit "
                          "both, or run `robmot regress --update`)", value)
    return tuple(None if v is None else float(v) for v in vals)


class _Map:
    """One mapping of the baseline file; every error names the file and the dotted field."""

    _NAMES = {str: "a string", list: "a list", dict: "a mapping", (int, float): "a number"}

    def __init__(self, d, where: str, path: str):
        if not isinstance(d, dict):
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

    def sub(self, key) -> _Map:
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
    allowed: float            # paired: the noise per seed; unpaired: the tolerance on the mean
    verdict: str              # ok | better | REGRESSED | n/a
    diff: float | None = None       # paired: mean over seeds of now - baseline
    half: float | None = None       # paired: 95 % t half-width of `diff` (None with one seed)
    n_pairs: int = 0                # seeds with the metric on both sides
    n_worse: int = 0                # of them, worse by more than the noise
    unpaired: str | None = None     # why the unpaired rule on the means was used
    why: str | None = None          # paired: the condition that decided (a key of WHY)
    tolerance: float | None = None  # paired: the unpaired tolerance on the mean (condition 3)

    @property
    def failed(self) -> bool:
        return self.verdict == "REGRESSED"

    @property
    def paired(self) -> bool:
        return self.unpaired is None and self.n_pairs > 0

    def message(self) -> str:
        if self.now is None:
            return (f"{self.case} {self.metric}: undefined now (no samples), baseline "
                    f"{self.baseline:.6g}")
        if self.baseline is None:
            return f"{self.case} {self.metric}: {self.now:.6g}, undefined in the baseline"
        sign = "-" if self.direction == "higher_better" else "+"
        if self.paired:
            ci = "" if self.half is None else f" ± {self.half:.3g}"
            how = f"; {WHY[self.why]}" if self.why else ""
            return (f"{self.case} {self.metric}: {self.now:.6g} vs baseline {self.baseline:.6g}"
                    f" (paired over {self.n_pairs} seeds: now - baseline {self.diff:+.4g}{ci}, "
                    f"{self.n_worse}/{self.n_pairs} seeds worse by more than the noise "
                    f"{self.allowed:.4g}{how}, {self.direction.replace('_', ' ')})")
        return (f"{self.case} {self.metric}: {self.now:.6g} vs baseline {self.baseline:.6g} "
                f"(unpaired: {self.unpaired}; tolerance {sign}{self.allowed:.6g}, "
                f"{self.direction.replace('_', ' ')})")


def compare(baseline: Baseline, result: SuiteResult) -> list[Check]:
    checks = []
    for e in baseline.expected:
        got = result.summaries.get(e.case, {})
        vals = [got[s].get(e.metric) for s in sorted(got)]
        defined = [v for v in vals if v is not None]
        now = float(np.mean(defined)) if defined else None
        checks.append(check(e, now, {s: got[s].get(e.metric) for s in got}))
    return checks


def check(e: Expected, now: float | None, now_per_seed: dict | None) -> Check:
    """One metric: the paired rule when the seeds pair up, else the unpaired rule on the means
    (the reason in `unpaired`). now_per_seed: {seed: value or None}."""
    base = Check(e.case, e.metric, e.value, now, e.direction, e.allowed(), verdict(e, now))
    if e.value is None or now is None:
        return base                       # n/a, or undefined now: REGRESSED either way
    why = _unpairable(e, now_per_seed)
    if why is not None:
        return replace(base, unpaired=why, diff=_r(_r(now) - e.value))
    pairs = [(b, _r(now_per_seed[s])) for s, b in zip(e.seeds, e.per_seed, strict=False)
             if b is not None and now_per_seed[s] is not None]
    if not pairs:
        return replace(base, unpaired="no seed has the metric on both sides",
                       diff=_r(_r(now) - e.value))
    diffs = [n - b for b, n in pairs]
    v, n_worse, why = paired_verdict(e, diffs, _r(now) - e.value)
    iv = _interval([round(d, DIGITS + 3) for d in diffs])
    return Check(e.case, e.metric, e.value, now, e.direction, e.noise(), v,
                 diff=iv.mean, half=iv.half, n_pairs=len(pairs), n_worse=n_worse, why=why,
                 tolerance=e.allowed())


def _unpairable(e: Expected, now_per_seed: dict | None) -> str | None:
    if e.per_seed is None:
        return "the baseline has no per_seed"
    if now_per_seed is None or sorted(now_per_seed) != sorted(e.seeds):
        return (f"seeds differ (baseline {list(e.seeds)}, now "
                f"{sorted(now_per_seed or ())})")
    return None


def _interval(xs: list[float]):
    return mean_ci(xs)


# the condition that decided a paired verdict (the table's rule column, the message)
WHY = {"seeds": "every seed beyond the noise",
       "ci": "mean beyond the noise, its 95 % CI excludes 0",
       "mean": "mean beyond the seed-spread tolerance"}


def paired_verdict(e: Expected, diffs: list[float],
                   mean_diff: float | None = None) -> tuple[str, int, str | None]:
    """(verdict, seeds worse by more than the noise, which condition decided: "seeds", "ci",
    "mean" or None) from per-seed now - baseline differences; mean_diff: now's mean minus the
    baseline's value (default: the mean of `diffs`). See the module docstring: the sign
    condition, the mean beyond the noise with its 95 % t-interval excluding zero, or the mean
    beyond the unpaired tolerance."""
    sign = 1.0 if e.direction == "higher_better" else -1.0
    gains = [round(sign * d, DIGITS + 3) for d in diffs]   # drop float noise of the subtraction
    mean_gain = round(sign * (math.fsum(diffs) / len(diffs) if mean_diff is None
                              else mean_diff), DIGITS + 3)
    nu, tol = e.noise(), e.allowed()
    iv = _interval(gains)
    worse = sum(g < -nu for g in gains)
    better = sum(g > nu for g in gains)
    for verdict_, n, inside, bound in (("REGRESSED", worse, lambda m, t: m < -t, iv.hi),
                                       ("better", better, lambda m, t: m > t, iv.lo)):
        if n == len(gains):
            return verdict_, worse, "seeds"
        if iv.half is not None and inside(iv.mean, nu) and inside(bound, 0.0):
            return verdict_, worse, "ci"
        if inside(mean_gain, tol):
            return verdict_, worse, "mean"
    return "ok", worse, None


def verdict(e: Expected, now: float | None) -> str:
    """The unpaired rule on the mean over seeds (used when the seeds cannot be paired)."""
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
