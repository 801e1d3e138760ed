"""Paired comparisons between any two trackers of a study, and drift read with its coverage.

Reference: the first tracker of the study file's `trackers:` that has runs in the table
(without a study file, the tracker of the table's first row — the study's expansion order);
every other tracker is compared with it. Runs are paired by (scenario, parameters, seed): the
same scenario, the same value of every parameter both trackers' runs have (a parameter only
one tracker has, null on every run of the other, is left out of the key), the same seed — so
both saw the same truth and the same detections. Per paired run d = other − reference; per
seed the d of its paired runs are averaged (counts are per run, as in the summary table);
then mean ± 95 % Student-t interval over the seeds (sim/report/stats.py). A metric that is
null on either side of a pair (a tracker that does not provide it) is not compared there; with
no pair left the cell is n/a. When a tracker has several runs per key (parameters only it
has), they are averaged within the key and the text says so.

Drift (`drift_mean_m`, …) is an average over the hidden frames a coasting track covers, so a
tracker that drops hidden cars early "drifts" less. A drift comparison is flagged when the two
trackers' mean `drift_coverage` over the paired runs differ a lot: the smaller is below
COVERAGE_RATIO (3/4) of the larger, or one of them is not available.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from sim.report.stats import Interval, is_value, mean_ci

COVERAGE_RATIO = 0.75
COVERAGE = "drift_coverage"
DRIFT = ("drift_mean_m", "drift_max_m", "drift_at_reappearance_m")
METRICS = ("HOTA", "MOTA", "IDF1", "IDSW", "FP", "FN", "drift_mean_m", "drift_coverage",
           "reid_rate", "ghost_tracks_confirmed", "ghost_frames_reported",
           "confirm_latency_frames")


@dataclass(frozen=True)
class Comparison:
    """other − reference for one metric, paired by (scenario, parameters, seed)."""
    reference: str
    other: str
    metric: str
    diff: Interval                    # over seeds of the per-seed mean paired difference
    per_seed: dict                    # {seed: mean paired difference}
    n_runs: int                       # paired runs behind it
    coverage: tuple[float | None, float | None] | None = None   # (reference, other), drift only

    def coverage_note(self) -> str | None:
        if self.coverage is None:
            return None
        return coverage_note(self.reference, self.coverage[0], self.other, self.coverage[1])


def coverage_note(a: str, cov_a: float | None, b: str, cov_b: float | None) -> str | None:
    """'drift at very different coverage: A covers 15 % of hidden frames, B 57 %' (coverages
    in percent, as the results table holds them), or None
    when the coverages are comparable (the smaller >= COVERAGE_RATIO × the larger)."""
    if not is_value(cov_a) or not is_value(cov_b):
        missing = " and ".join(n for n, c in ((a, cov_a), (b, cov_b)) if not is_value(c))
        return (f"drift coverage not available for {missing}: the drifts may average over "
                "different hidden frames")
    lo, hi = sorted((cov_a, cov_b))
    if hi <= 0 or lo >= COVERAGE_RATIO * hi - 1e-12:      # the ratio itself, not float noise
        return None
    return (f"drift at very different coverage: {a} covers {cov_a:.0f} % of hidden "
            f"frames, {b} {cov_b:.0f} %")


def reference_tracker(res) -> str:
    trackers = set(res.values("tracker"))
    listed = res.study_spec.get("trackers")
    for t in listed if isinstance(listed, list) else []:
        if t in trackers:
            return t
    return res.rows[0]["tracker"]


def others(res, ref: str) -> list[str]:
    listed = res.study_spec.get("trackers")
    order = [t for t in (listed if isinstance(listed, list) else []) if isinstance(t, str)]
    present = res.values("tracker")
    out = [t for t in order if t in present and t != ref]
    return out + [t for t in present if t != ref and t not in out]


def key_params(res, a_rows: list[dict], b_rows: list[dict]) -> list[str]:
    """The parameters both trackers' runs have (non-null on some run of each)."""
    return [p for p in res.params
            if any(r.get(p) is not None for r in a_rows)
            and any(r.get(p) is not None for r in b_rows)]


def _key(r: dict, params: list[str]) -> tuple:
    return (r["scenario"], r["seed"]) + tuple(_hashable(r.get(p)) for p in params)


def _hashable(v):
    return tuple(map(_hashable, v)) if isinstance(v, (list, tuple)) else v


def _by_key(rows: list[dict], params: list[str], metric: str) -> dict[tuple, float]:
    """{key: mean of the metric over the runs with that key} (non-null values only)."""
    cells: dict[tuple, list[float]] = {}
    for r in rows:
        v = r.get(metric)
        if is_value(v):
            cells.setdefault(_key(r, params), []).append(float(v))
    return {k: math.fsum(xs) / len(xs) for k, xs in cells.items()}


def _per_seed_mean(pairs: dict[tuple, float]) -> dict:
    by_seed: dict = {}
    for k, d in pairs.items():
        by_seed.setdefault(k[1], []).append(d)
    return {s: math.fsum(xs) / len(xs) for s, xs in sorted(by_seed.items())}


def compare(res, ref: str, other: str, metric: str, scenario: str | None = None) -> Comparison:
    """other − ref on every scenario, or on one (`scenario`)."""
    eq = {} if scenario is None else {"scenario": scenario}
    a_rows, b_rows = res.where(tracker=ref, **eq), res.where(tracker=other, **eq)
    params = key_params(res, res.where(tracker=ref), res.where(tracker=other))
    a, b = _by_key(a_rows, params, metric), _by_key(b_rows, params, metric)
    pairs = {k: b[k] - a[k] for k in a.keys() & b.keys()}
    seeds = _per_seed_mean(pairs)
    cov = None
    if metric in DRIFT:
        cov = (_coverage(a_rows, params, pairs), _coverage(b_rows, params, pairs))
    return Comparison(ref, other, metric, mean_ci(seeds.values()), seeds, len(pairs), cov)


def _coverage(rows: list[dict], params: list[str], pairs: dict) -> float | None:
    """Mean drift_coverage over the paired runs' keys (per seed first, then over seeds)."""
    c = _by_key(rows, params, COVERAGE)
    by_seed: dict = {}
    for k in pairs:
        if k in c:
            by_seed.setdefault(k[1], []).append(c[k])
    if not by_seed:
        return None
    return mean_ci(math.fsum(xs) / len(xs) for xs in by_seed.values()).mean


def duplicated(res, tracker: str, other: str) -> int:
    """How many keys have more than one run of `tracker` (parameters only it has)."""
    rows, o = res.where(tracker=tracker), res.where(tracker=other)
    params = key_params(res, rows, o)
    seen: dict[tuple, int] = {}
    for r in rows:
        k = _key(r, params)
        seen[k] = seen.get(k, 0) + 1
    return sum(n > 1 for n in seen.values())
