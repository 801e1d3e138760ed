"""The search space of `robmot tune`: TrackerConfig's thresholds, their ranges, and the map
between the optimiser's parameters and config values.

Thresholds (what ``--fields`` may name), with the paper's symbols:

    alpha_legit               α_legit   confirm a track once f_t > α_legit      [score units]
    alpha_nconf               α_nconf   a detection with s ≥ α_nconf passes the gate  [score]
    alpha_conf                α_conf    one with s ≤ α_conf is dropped                [score]
    sigma                     σ         association and gate radius (BEV)             [m]
    sigma_est_certainty       σ_est     drop a track once P_xx or P_yy exceeds it     [m²]
    score_floor               —         in f_t a score s ≤ floor counts as the floor  [score]
    baseline_score_threshold  —         use_validity=false: keep detections s ≥ it    [score]
    baseline_max_age          —         use_validity=false: end after this many misses [frames]

A threshold a fixed switch makes inert (score_floor under validity_score=code, the validity
fields under use_validity=false, the baseline ones under use_validity=true) is not searched;
naming it is an error. Without ``--fields`` every active threshold not fixed by ``--set`` is.

Ranges. A field in score units takes its range from the tuning data's detection scores
(detectors' native scores are not normalised: CasA's run from −7 to 10, SECOND's from −2.2 to
3.2): α_conf, α_nconf and the baseline threshold span the 0.5–99.5 % quantiles; α_legit
0.02–10 × S, S the 99 % quantile (f_t grows by about s per detected frame, so from "confirmed by
its first detection" to "after ten of the detector's best"), log-uniform; score_floor
0.001–S, log-uniform (a floor of 1 is the authors' code's max(s, 1)). Metric fields have fixed
ranges: σ 0.5–6 m, σ_est 0.5–50 m² (log), max age 1–40 frames. A range is widened to hold the
start value; ``--range FIELD=LO:HI`` replaces one.

Parametrisation. The gate needs α_conf ≤ α_nconf. When both are searched the optimiser draws
α_conf in its range and ``alpha_nconf_frac`` u in [0, 1], and α_nconf = a + u·(hi − a) with
a = max(α_conf, lo) over α_nconf's range [lo, hi]: every point is a valid configuration.
"""
from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, fields

import numpy as np

from sim.base.errors import UserError
from sim.trackers.protocol import factory_parameters

THRESHOLDS: dict[str, str] = {
    "alpha_legit": "α_legit: confirm once f_t > α_legit [score units]",
    "alpha_nconf": "α_nconf: detections with score >= α_nconf pass the gate [score]",
    "alpha_conf": "α_conf: detections with score <= α_conf are dropped [score]",
    "sigma": "σ: association and gate radius [m]",
    "sigma_est_certainty": "σ_est_certainty: drop a track once P_xx or P_yy exceeds it [m²]",
    "score_floor": "score floor of the paper's validity score [score]",
    "baseline_score_threshold": "baseline (no validity): keep detections with score >= it",
    "baseline_max_age": "baseline (no validity): end a track after this many missed frames",
}
_VALIDITY = ("alpha_legit", "alpha_nconf", "alpha_conf", "sigma_est_certainty", "score_floor")
_BASELINE = ("baseline_score_threshold", "baseline_max_age")
FRAC = "alpha_nconf_frac"     # the optimiser's parameter for α_nconf when α_conf is searched too


@dataclass(frozen=True)
class Range:
    low: float
    high: float
    log: bool = False
    integer: bool = False

    def clip(self, v: float) -> float:
        return min(max(v, self.low), self.high)

    def to_dict(self) -> dict:
        d = {"low": _num(self.low), "high": _num(self.high)}
        if self.log:
            d["log"] = True
        if self.integer:
            d["integer"] = True
        return d


@dataclass(frozen=True)
class ScoreStats:
    """What the score-unit ranges are drawn from (the tuning data's detection scores)."""

    q005: float
    q995: float
    q99: float
    n: int

    @classmethod
    def of(cls, scores) -> ScoreStats:
        s = np.asarray(scores, dtype=float)
        s = s[np.isfinite(s)]
        if not s.size:
            raise UserError("the tuning data has no detection scores")
        q005, q99, q995 = np.quantile(s, [0.005, 0.99, 0.995])
        return cls(float(q005), float(q995), float(q99), int(s.size))


@dataclass(frozen=True)
class Space:
    """Searched fields and their ranges (field order = the order given)."""

    ranges: dict          # field -> Range

    @property
    def fields(self) -> tuple[str, ...]:
        return tuple(self.ranges)

    def _both_gates(self) -> bool:
        return "alpha_conf" in self.ranges and "alpha_nconf" in self.ranges

    def params(self) -> dict[str, Range]:
        """The optimiser's parameters: the fields, with α_nconf as a fraction when α_conf is
        searched too."""
        out = dict(self.ranges)
        if self._both_gates():
            del out["alpha_nconf"]
            out[FRAC] = Range(0.0, 1.0)
        return out

    def values(self, params: dict) -> dict:
        """Optimiser parameters -> TrackerConfig field values, floats to 4 significant digits
        (the configuration scored is the one a preset file writes down)."""
        out = {}
        for name in sorted(self.ranges, key=lambda n: n == "alpha_nconf"):   # α_conf first
            r = self.ranges[name]
            if r.integer:
                out[name] = int(params[name])
            elif name == "alpha_nconf" and self._both_gates():
                a = max(out["alpha_conf"], r.low)
                out[name] = max(a, r.clip(_sig(a + float(params[FRAC]) * (r.high - a))))
            else:
                out[name] = r.clip(_sig(float(params[name])))
        return {n: out[n] for n in self.ranges}

    def params_of(self, values: dict) -> dict:
        """TrackerConfig field values (inside the ranges) -> optimiser parameters."""
        out = {}
        for name, r in self.params().items():
            if name == FRAC:
                lo, hi = self.ranges["alpha_nconf"].low, self.ranges["alpha_nconf"].high
                a = max(values["alpha_conf"], lo)
                out[name] = 0.0 if hi <= a else min(1.0, max(0.0, (values["alpha_nconf"] - a)
                                                             / (hi - a)))
            else:
                out[name] = int(values[name]) if r.integer else float(r.clip(values[name]))
        return out

    def distributions(self) -> dict:
        import optuna  # optional: optuna (the testbed extra)

        return {name: (optuna.distributions.IntDistribution(int(r.low), int(r.high))
                       if r.integer else
                       optuna.distributions.FloatDistribution(r.low, r.high, log=r.log))
                for name, r in self.params().items()}

    def to_dict(self) -> dict:
        return {name: r.to_dict() for name, r in self.ranges.items()}

    @classmethod
    def from_dict(cls, d: dict) -> Space:
        """The inverse of to_dict (a preset file's tuned.space)."""
        return cls({name: Range(float(r["low"]), float(r["high"]), bool(r.get("log")),
                                bool(r.get("integer"))) for name, r in d.items()})


# ----------------------------------------------------------------------------------------
def inactive_reason(name: str, base) -> str | None:
    """Why threshold `name` has no effect under the base config's switches (None: it has)."""
    if name in _VALIDITY and not base.use_validity:
        return "has no effect with use_validity=false"
    if name in _BASELINE and base.use_validity:
        return "is only used with use_validity=false"
    if name == "score_floor" and base.validity_score == "code":
        return "has no effect with validity_score=code (the score is max(s, 1))"
    return None


def default_fields(base, fixed: dict) -> tuple[str, ...]:
    return tuple(n for n in THRESHOLDS if inactive_reason(n, base) is None and n not in fixed)


def default_range(name: str, stats: ScoreStats) -> Range:
    S = max(stats.q99, 1e-3)
    return {
        "alpha_legit": Range(0.02 * S, 10 * S, log=True),
        "alpha_nconf": Range(stats.q005, stats.q995),
        "alpha_conf": Range(stats.q005, stats.q995),
        "sigma": Range(0.5, 6.0),
        "sigma_est_certainty": Range(0.5, 50.0, log=True),
        "score_floor": Range(1e-3, max(S, 2e-3), log=True),
        "baseline_score_threshold": Range(stats.q005, stats.q995),
        "baseline_max_age": Range(1, 40, integer=True),
    }[name]


def _check_threshold(flag: str, n: str, known) -> None:
    """UserError naming `flag` unless `n` is a TrackerConfig field that is a threshold."""
    if n not in known:
        raise UserError(f"{flag} {n}: not a TrackerConfig field; thresholds: "
                        + ", ".join(THRESHOLDS))
    if n not in THRESHOLDS:
        raise UserError(f"{flag} {n}: not a threshold (a switch or model parameter stays "
                        "as the preset or --set has it); thresholds: " + ", ".join(THRESHOLDS))


def check_ranges(base, ranges: dict) -> None:
    """--range FIELD=LO:HI checked before any data is read: FIELD a threshold, LO < HIGH,
    both ends values the field takes (TrackerConfig's own validation, robmot/config.py: σ > 0,
    an integer field's bounds, ...). One UserError naming the flag and the field."""
    known = {f.name for f in fields(base)}
    for n, (lo, hi) in ranges.items():
        _check_threshold("--range", n, known)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise UserError(f"--range {n}={lo:g}:{hi:g}: expected LOW < HIGH")
        integer = default_range(n, ScoreStats(0.0, 1.0, 1.0, 1)).integer
        for end in (lo, hi):
            v = int(end) if integer else float(end)
            try:
                base.replace(**{n: v})
            except ValueError as exc:
                msg = str(exc)
                if msg.startswith(f"TrackerConfig.{n}:"):    # its own bound (not the gate's
                    raise UserError(f"--range {n}={lo:g}:{hi:g}: both ends must be values "
                                    f"{n} takes: {msg.split(': ', 1)[1]}") from None  # pairing)


def build_space(base, names, stats: ScoreStats, ranges: dict | None = None,
                fixed: dict | None = None) -> Space:
    """The space over `names` (None: default_fields), each range containing the base value.

    base: the start TrackerConfig (preset + --set); fixed: the --set fields (not searchable);
    ranges: field -> (low, high) from --range. Bad input is a UserError."""
    fixed = dict(fixed or {})
    ranges = dict(ranges or {})
    known = {f.name for f in fields(base)}
    names = default_fields(base, fixed) if names is None else tuple(dict.fromkeys(names))
    if not names:
        raise UserError("empty search space: no threshold to search (--fields names none, or "
                        "--set fixes them all); thresholds: " + ", ".join(THRESHOLDS))
    check_ranges(base, ranges)
    for n in list(names) + [r for r in ranges if r not in names]:
        flag = "--fields" if n in names else "--range"    # the flag that named it
        _check_threshold(flag, n, known)
        if n in fixed:
            raise UserError(f"{flag} {n}: fixed by --set {n}={fixed[n]}; search it or fix it")
        reason = inactive_reason(n, base)
        if reason:
            raise UserError(f"{flag} {n}: {reason}")
    extra = sorted(set(ranges) - set(names))
    if extra:
        raise UserError(f"--range {extra[0]}: not among the searched fields ({', '.join(names)})")
    out = {}
    for n in names:
        r = default_range(n, stats)
        if n in ranges:
            lo, hi = ranges[n]
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise UserError(f"--range {n}={lo}:{hi}: expected LOW < HIGH")
            if r.log and lo <= 0:
                raise UserError(f"--range {n}={lo}:{hi}: expected LOW > 0 (searched on a log "
                                "scale)")
            r = Range(lo, hi, r.log, r.integer)
        else:
            v = getattr(base, n)
            r = Range(min(r.low, v), max(r.high, v), r.log and min(r.low, v) > 0, r.integer)
        out[n] = r
    return Space(_gate_order(out, base))


def _gate_order(ranges: dict, base) -> dict:
    """Keep α_conf ≤ α_nconf reachable when only one of them is searched."""
    c, nc = ranges.get("alpha_conf"), ranges.get("alpha_nconf")
    if c is not None and nc is None:
        ranges["alpha_conf"] = c = Range(c.low, min(c.high, base.alpha_nconf))
        if not c.low < c.high:
            raise UserError(f"--fields alpha_conf: its range is empty below the fixed "
                            f"alpha_nconf={base.alpha_nconf}")
    if nc is not None and c is None:
        ranges["alpha_nconf"] = nc = Range(max(nc.low, base.alpha_conf), nc.high)
        if not nc.low < nc.high:
            raise UserError(f"--fields alpha_nconf: its range is empty above the fixed "
                            f"alpha_conf={base.alpha_conf}")
    if c is not None and nc is not None and c.high > nc.high:
        ranges["alpha_conf"] = Range(c.low, nc.high)
    return ranges


def parse_ranges(items) -> dict:
    """['sigma=1:4', ...] -> {'sigma': (1.0, 4.0)}."""
    out = {}
    for item in items or ():
        name, sep, rest = item.partition("=")
        lo, sep2, hi = rest.partition(":")
        try:
            if not (sep and sep2 and name.strip()):
                raise ValueError
            out[name.strip()] = (float(lo), float(hi))
        except ValueError:
            raise UserError(f"--range {item!r}: expected FIELD=LOW:HIGH, e.g. sigma=1:4") from None
    return out


def _sig(v: float, digits: int = 4) -> float:
    return float(f"{v:.{digits}g}")


def _num(v):
    return int(v) if float(v).is_integer() and abs(v) < 1e15 else round(float(v), 6)


# ----------------------------------------------------------------------------------------
# your own tracker (the tracker protocol, docs/trackers.md)
def plugin_space(name: str, factory, names, ranges: dict | None = None,
                 fixed: dict | None = None) -> tuple[Space, dict]:
    """(space, start values) of a tracker's own settings. The factory may declare its search
    space as an attribute ``search_space = {setting: {"low": .., "high": .., "log": bool,
    "integer": bool}}`` (or ``(low, high)``); --range SETTING=LO:HI gives or replaces one (of a
    setting of the factory). Start values: the fixed --tracker-set value, else the factory's
    default (a number), widened into the range."""

    fixed = dict(fixed or {})
    ranges = dict(ranges or {})
    declared = getattr(factory, "search_space", None) or {}
    params, _ = factory_parameters(factory)
    space: dict[str, Range] = {}
    for k, spec in dict(declared).items():
        try:
            if isinstance(spec, dict):
                r = Range(float(spec["low"]), float(spec["high"]), bool(spec.get("log")),
                          bool(spec.get("integer")))
            else:
                lo, hi = spec
                r = Range(
                    float(lo), float(hi), integer=isinstance(lo, int) and isinstance(hi, int)
                )
        except (KeyError, TypeError, ValueError):
            raise UserError(
                f"tracker {name!r}: search_space[{k!r}]: expected {{low, high, "
                f"log?, integer?}} or (low, high), got {spec!r}"
            ) from None
        if not r.low < r.high or (r.log and r.low <= 0):
            raise UserError(f"tracker {name!r}: search_space[{k!r}]: expected low < high "
                            "(and low > 0 on a log scale)")
        space[k] = r
    for k, (lo, hi) in ranges.items():
        if k not in params and k not in space:
            raise UserError(f"--range {k}: not a setting of tracker {name!r} (its factory takes: "
                            f"{', '.join(params) or 'none'})")
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise UserError(f"--range {k}={lo}:{hi}: expected LOW < HIGH")
        old = space.get(k)
        default = params.get(k)
        integer = old.integer if old is not None else (isinstance(default, int)
                                                       and not isinstance(default, bool))
        space[k] = Range(lo, hi, bool(old and old.log and lo > 0), integer)
    if names is None:
        names = tuple(k for k in space if k not in fixed)
    names = tuple(dict.fromkeys(names))
    if not names:
        raise UserError(f"empty search space: tracker {name!r} declares no search_space "
                        "(give one with --range SETTING=LO:HI, or as the factory's "
                        "search_space attribute: docs/trackers.md)")
    out, start = {}, {}
    for k in names:
        if k in fixed:
            raise UserError(f"--fields {k}: fixed by --tracker-set {k}={fixed[k]}; search it "
                            "or fix it")
        if k not in space:
            raise UserError(f"--fields {k}: no range for setting {k!r} of tracker {name!r} "
                            f"(declared: {', '.join(space) or 'none'}; give --range {k}=LO:HI)")
        r = space[k]
        v = params.get(k, inspect.Parameter.empty)
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
            v = (r.low + r.high) / 2 if not r.log else math.sqrt(r.low * r.high)
            v = int(round(v)) if r.integer else v
        lo, hi = min(r.low, v), max(r.high, v)
        out[k] = Range(lo, hi, r.log and lo > 0, r.integer)
        start[k] = int(v) if r.integer else float(v)
    return Space(out), start
