"""Mean ± 95 % t-interval over seeds, and the seed-level values they are computed from.

The seed is the replicate: two runs with the same seed share their truth and their sensor
noise (common random numbers), so a comparison between two trackers or two settings is paired
by seed. Everything else that varies inside a group (e.g. the scenarios of a mix) is first
averaged within each seed — or summed, for counts such as IDSW and MT, the way a dataset's
sequences add up — and the interval is taken over those per-seed values:

    mean ± t_{0.975, n-1} · s / sqrt(n),   s = the sample standard deviation (ddof = 1)

With n = 1 there is no interval (half-width None). Nulls and NaNs are left out before n is
counted, so n is always the number of seeds that had a value.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

LEVEL = 0.95


@dataclass(frozen=True)
class Interval:
    mean: float | None      # None when there is no value at all
    half: float | None      # half-width of the interval; None when n < 2
    n: int                  # number of values (seeds) behind it

    @property
    def lo(self) -> float | None:
        return None if self.mean is None or self.half is None else self.mean - self.half

    @property
    def hi(self) -> float | None:
        return None if self.mean is None or self.half is None else self.mean + self.half

    def excludes_zero(self) -> bool:
        return self.half is not None and (self.lo > 0 or self.hi < 0)


def is_value(v) -> bool:
    return v is not None and not (isinstance(v, float) and math.isnan(v)) \
        and not isinstance(v, bool) and isinstance(v, (int, float))


def t_critical(n: int, level: float = LEVEL) -> float:
    """Two-sided Student-t quantile for n values (n - 1 degrees of freedom)."""
    from scipy.stats import t  # start-up: loads scipy.stats

    return float(t.ppf(0.5 + level / 2.0, n - 1))


def mean_ci(values: Iterable, level: float = LEVEL) -> Interval:
    """Mean and t-interval half-width of the non-null values."""
    xs = [float(v) for v in values if is_value(v)]
    n = len(xs)
    if n == 0:
        return Interval(None, None, 0)
    mean = math.fsum(xs) / n
    if n < 2:
        return Interval(mean, None, 1)
    var = math.fsum((x - mean) ** 2 for x in xs) / (n - 1)
    return Interval(mean, t_critical(n, level) * math.sqrt(var) / math.sqrt(n), n)


def _mean(xs: list[float]) -> float:
    return math.fsum(xs) / len(xs)


AGGREGATES: dict[str, Callable[[list[float]], float]] = {"mean": _mean, "sum": math.fsum}


def per_seed(rows: list[dict], group_keys: tuple[str, ...], metric: str,
             how: str = "mean") -> dict[tuple, dict[int, float]]:
    """{group: {seed: value}}: rows grouped by `group_keys`, then by seed, the metric's non-null
    values of each (group, seed) averaged (how="mean") or added (how="sum")."""
    agg = AGGREGATES[how]
    cells: dict[tuple, dict[int, list[float]]] = {}
    for r in rows:
        v = r.get(metric)
        if not is_value(v):
            continue
        g = tuple(r.get(k) for k in group_keys)
        cells.setdefault(g, {}).setdefault(r["seed"], []).append(float(v))
    return {g: {s: agg(xs) for s, xs in sorted(by_seed.items())} for g, by_seed in cells.items()}


def group_intervals(rows: list[dict], group_keys: tuple[str, ...], metric: str,
                    how: str = "mean") -> dict[tuple, Interval]:
    """{group: mean ± CI over seeds} (see `per_seed`)."""
    return {g: mean_ci(v.values()) for g, v in per_seed(rows, group_keys, metric, how).items()}


def paired_difference(a: dict[int, float], b: dict[int, float]) -> Interval:
    """Mean ± CI of a[seed] − b[seed] over the seeds both have (a paired comparison)."""
    return mean_ci(a[s] - b[s] for s in sorted(set(a) & set(b)))
