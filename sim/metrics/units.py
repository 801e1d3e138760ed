"""The one unit of every score and rate a user sees: percent (0-100), and the conversion to it.

HOTA, DetA, AssA, LocA, MOTA, MOTP, IDF1 and every rate (reid_rate, drift_coverage, DetRe,
IDP, ...) are percentages in everything the testbed writes or prints: `robmot run` lines, a
run folder's metrics.json, `robmot eval` (table and --json), a study's results.d records and
results.parquet, its report, `robmot regress` baselines and tables. Percent is what KITTI's
and TrackEval's printed tables, the paper and the reports use (docs/testbed.md "Units").
Counts (IDSW, FP, FN, MT, ...) stay counts, distances metres, latencies frames.

The compiled metrics (sim.metrics.evaluate, combine, the KITTI evaluation) keep fractions in
memory; ``for_output`` converts a result where it leaves for a file or a printout
(``in_percent`` a part of one: the experiments' scores where they leave the evaluation), and
``to_percent`` is the only place that scales by 100; ``cell`` formats a text table's cell.
Every file that holds rates says so in a ``units`` field (``UNITS``); a file without it was
written before (fractions) and is converted on read by ``read_metrics`` / ``read_flat`` /
``current`` (never guessed from the magnitudes).
"""
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

UNIT = "percent"
UNITS = {"rates": UNIT}          # the `units` field of every file that holds rates
UNITS_TEXT = "rates (HOTA, MOTA, IDF1, DetA, AssA, reid_rate, ...) in percent, 0-100"

# the scores and rates; fractions inside sim.metrics, percent (0-100) in every output
RATES = frozenset({
    "HOTA", "DetA", "AssA", "DetRe", "DetPr", "AssRe", "AssPr", "LocA", "OWTA",
    "MOTA", "MOTP", "MODA", "IDF1", "IDP", "IDR", "sMOTA", "sAMOTA", "AMOTA", "AMOTP",
    "recall", "precision", "reid_rate", "drift_coverage", "id_kept_after_gap",
})
_SKIP = frozenset({"raw", "units", "unavailable", "by_alpha"})   # kept as written


def base(key: str) -> str:
    """The metric a column or key names: 'MOTA@0-30' -> 'MOTA', 'HOTA(0.5)' -> 'HOTA'."""
    return key.split("@", 1)[0].split("(", 1)[0].strip()


def is_rate(key, extra=frozenset()) -> bool:
    return isinstance(key, str) and (base(key) in RATES or key in extra)


def to_percent(x: Any) -> Any:
    """The one scaling of the testbed: a fraction (None stays None) in percent."""
    if x is None or isinstance(x, bool):
        return x
    return 100.0 * x


def cell(values: dict, col: str, rates) -> str:
    """One cell of a text table (`robmot eval`'s 2D and 3D tables): "-" for a missing or None
    value, a rate (``col`` in ``rates``, the table's rate set) in percent with 2 decimals, any
    other value (a count) as an integer."""
    v = values.get(col)
    if v is None:
        return "-"
    if col in rates:
        return f"{to_percent(v):.2f}"
    return str(int(v))


def _scaled(obj, extra=frozenset()):
    if isinstance(obj, dict):
        return {k: obj[k] if k in _SKIP else
                (to_percent(v) if is_rate(k, extra) and isinstance(v, (int, float))
                 else _scaled(v, extra))
                for k, v in obj.items()}
    if isinstance(obj, list):
        return [_scaled(v, extra) for v in obj]
    return obj


def for_output(metrics: dict, extra=frozenset()) -> dict:
    """A result dict (metrics.json content, `robmot eval --json`, a study record's flat
    metrics) with every rate in percent and the ``units`` field stated. Raw counts ("raw")
    and reasons ("unavailable") are kept as they are; the input is not changed. ``extra``:
    keys that are rates in this result only (AB3DMOT's MT, PT, ML: shares of the tracks)."""
    if metrics.get("units") == UNITS:
        return dict(metrics)
    return {**_scaled(metrics, frozenset(extra)), "units": dict(UNITS)}


def in_percent(values, extra=frozenset()):
    """A mapping (or list) from sim.metrics' fractions with every rate (``RATES``, ``extra``) in
    percent, at any depth, and no ``units`` field added: for a part of a file (an experiment's
    scores) whose top level states ``UNITS``. The input is not changed."""
    return _scaled(values, frozenset(extra))


def current(data: dict, where: str, field: str = "units") -> bool:
    """Whether a file's content (a dict with the file's top level) is in the current unit: True
    for ``units`` == ``UNITS``, False for no ``units`` field (written before rates were
    percent: the reader converts); any other ``units`` is a ConfigError naming file and field."""
    u = data.get("units")
    if u is None:
        return False
    if u != UNITS:
        from sim.base.errors import ConfigError  # start-up: loads sim.base.errors

        raise ConfigError(where, field, repr(UNITS), u)
    return True


def read_metrics(data: dict, where: str, field: str = "units") -> dict:
    """File content (metrics.json, a study record, an eval --json object) in the current unit:
    without a ``units`` field it is a file written before rates were percent (fractions) and is
    converted; a ``units`` field other than ``UNITS`` is a ConfigError naming file and field."""
    u = data.get("units")
    if u is None:
        return for_output(data)
    if u != UNITS:
        from sim.base.errors import ConfigError  # start-up: loads sim.base.errors

        raise ConfigError(where, field, repr(UNITS), u)
    return data


def read_flat(values: dict, units) -> dict:
    """A flat {metric: value} mapping (a study record's metrics, a results-table row) read
    with its file's ``units`` (None: written before, fractions): in the current unit."""
    return values if units == UNITS else _scaled(values)


def read_json(path, convert: Callable[[Any], Any]) -> Any:
    """A results file's content in the current unit: the JSON of ``path`` as it is when its
    ``units`` field is ``UNITS``; ``convert(content)`` (the file's own conversion of its
    fractions, which states ``UNITS``) when it has none, or when its top level is not a mapping
    (a bare list, as some were written), because it was written before rates were percent;
    another ``units`` is a ConfigError naming the file and the field."""
    import json  # start-up: loads json

    p = Path(path)
    data = json.loads(p.read_text(encoding="utf-8"))
    if isinstance(data, dict) and current(data, str(p)):
        return data
    return convert(data)


def read_tuned(tuned: dict, where: str, field: str = "tuned.units") -> dict:
    """A preset file's ``tuned:`` block (what `robmot tune` recorded) in the current unit: its
    ``value`` and ``start_value`` (the objective, a rate) and the rates of its ``metrics`` in
    percent. A block without ``units`` was written before the objective was stored in percent
    (fractions) and is converted; any other ``units`` is a ConfigError naming file and field."""
    if current(tuned, where, field):
        return tuned
    out = dict(tuned)
    rate = is_rate(tuned.get("objective"))
    for k in ("value", "start_value"):
        if rate and _number(out.get(k)):
            out[k] = round(to_percent(out[k]), 6)
    if isinstance(out.get("metrics"), dict):
        out["metrics"] = {k: round(to_percent(v), 6) if is_rate(k) and _number(v) else v
                          for k, v in out["metrics"].items()}
    out["units"] = dict(UNITS)
    return out


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def as_fractions(values: dict) -> dict:
    """The inverse of ``read_flat``: a flat {metric: value} row in the current unit with every
    rate as a fraction again, for a number stated in the scores' own scale (sim.experiments.
    peers: the largest difference of any score against a reference file)."""
    return {k: v / 100.0 if is_rate(k) and isinstance(v, (int, float))
            and not isinstance(v, bool) else v for k, v in values.items()}
