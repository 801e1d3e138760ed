"""Markdown tables and the formatting of metric values (units, percentages, intervals)."""
from __future__ import annotations

from sim.metrics.units import RATES
from sim.report.stats import Interval

# rates, in percent (0-100; MOTA may be negative) in the results table as everywhere
# (sim.metrics.units), shown with [%]
PERCENT = RATES
UNITS = {"drift_mean_m": "m", "drift_max_m": "m", "drift_at_reappearance_m": "m",
         "confirm_latency_frames": "frames", "wall_s": "s"}
NAMES = {"drift_mean_m": "drift mean", "drift_max_m": "drift max",
         "drift_at_reappearance_m": "drift at reappearance", "drift_coverage": "drift coverage",
         "reid_rate": "re-id rate", "ghost_tracks_confirmed": "ghost tracks confirmed",
         "ghost_frames_reported": "ghost frames reported",
         "confirm_latency_frames": "confirmation latency", "wall_s": "run time"}


def base(metric: str) -> str:
    return metric.split("@", 1)[0]


def scale(metric: str) -> float:
    """The display factor of a metric: 1 (the table's rates are percent already; kept for the
    figure panels' "scale" field)."""
    return 1.0


def label(metric: str) -> str:
    """'MOTA [%]', 'drift mean [m]', 'IDSW' — a column header or axis label with its unit."""
    b = base(metric)
    name = NAMES.get(b, b)
    unit = "%" if b in PERCENT else UNITS.get(b)
    rng = f" @ {metric.split('@', 1)[1]} m" if "@" in metric else ""
    return f"{name}{rng} [{unit}]" if unit else f"{name}{rng}"


def _digits(metric: str) -> int:
    b = base(metric)
    if b in PERCENT:
        return 1
    if b in UNITS and UNITS[b] == "m":
        return 2
    return 1


def fmt(iv: Interval | None, metric: str, show_n: bool = False, signed: bool = False) -> str:
    """'85.1 ± 1.2' (the mean and the 95 % half-width, in the metric's display unit);
    `signed` writes the mean with its sign, for differences."""
    if iv is None or iv.mean is None:
        return "n/a"
    s = scale(metric)
    d = _digits(metric)
    out = f"{iv.mean * s:{'+' if signed else ''}.{d}f}"
    if iv.half is not None:
        out += f" ± {iv.half * s:.{d}f}"
    if show_n:
        out += f" (n={iv.n})"
    return out


def fmt_delta(iv: Interval | None, metric: str) -> str:
    return fmt(iv, metric, signed=True)


def markdown(header: list[str], rows: list[list], align: list[str] | None = None) -> str:
    """A GitHub-flavoured Markdown table; align: 'l' or 'r' per column (default: first l)."""
    align = align or ["l"] + ["r"] * (len(header) - 1)
    esc = [[str(c).replace("|", "\\|") for c in row] for row in rows]
    lines = ["| " + " | ".join(str(h).replace("|", "\\|") for h in header) + " |",
             "|" + "|".join(":---" if a == "l" else "---:" for a in align) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in esc]
    return "\n".join(lines)
