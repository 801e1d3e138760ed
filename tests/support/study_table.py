"""A synthetic results table in the study engine's format (sim/study/table.py), shared by
tests/sim/report and tests/system."""
from __future__ import annotations

import json

import numpy as np

PROFILES = ("virconv", "casa", "pointrcnn", "pvrcnn", "second")


def _metrics(rng, tracker, profile, sigma, ghost):
    good = {"robmot": 0.8, "robmot-no-dt": 0.72, "robmot-no-validity": 0.6}[tracker]
    good -= 0.05 * (sigma - 1) + 0.03 * ghost + 0.01 * PROFILES.index(profile)
    noise = rng.normal(0, 0.01)
    m = {"HOTA": good + noise, "DetA": good, "AssA": good, "MOTA": good - 0.05 + noise,
         "MOTP": 0.8, "IDSW": int(rng.integers(0, 4)), "IDF1": good, "MT": int(rng.integers(3, 6)),
         "ML": 0, "FP": int(rng.integers(0, 30)), "FN": int(rng.integers(10, 50)),
         "drift_mean_m": 0.3 + 0.1 * sigma + (0.2 if tracker == "robmot-no-dt" else 0.0),
         "drift_max_m": 1.0, "reid_rate": None if ghost == 0 else 0.5,
         "ghost_tracks_confirmed": int(ghost * (3 if tracker == "robmot-no-validity" else 1)),
         "ghost_frames_reported": int(ghost * 10), "confirm_latency_frames": 12.0}
    for b in ("0-30", "30-50", "50-inf"):
        m[f"MOTA@{b}"] = m["MOTA"] - 0.1 * ("0-30", "30-50", "50-inf").index(b)
        m[f"IDSW@{b}"] = 0
    return m


def write_table(path, with_metrics=True):
    import pyarrow as pa
    import pyarrow.parquet as pq

    rng = np.random.default_rng(1)
    recs = []
    for profile in ("casa", "pvrcnn"):
        for sigma in (1.0, 2.0):
            for ghost in (0.0, 1.0):
                for tracker in ("robmot", "robmot-no-dt", "robmot-no-validity"):
                    for seed in range(3):
                        recs.append({"run_id": f"{len(recs):016x}", "study": "synthetic",
                                     "scenario": "parked_drift", "tracker": tracker, "seed": seed,
                                     "noise.profile": profile, "tracker.preset": profile,
                                     "noise.sigma_scale": sigma, "noise.ghost_birth_rate": ghost,
                                     **(_metrics(rng, tracker, profile, sigma, ghost)
                                        if with_metrics else {}),
                                     "wall_s": 0.5})
    cols = {k: [r.get(k) for r in recs] for k in recs[0]}
    table = pa.table(cols)
    params = ["noise.profile", "tracker.preset", "noise.sigma_scale", "noise.ghost_birth_rate"]
    metrics = [k for k in recs[0] if k not in params and k not in
               ("run_id", "study", "scenario", "tracker", "seed", "wall_s")]
    meta = {"robmot.study": "synthetic",
            "robmot.columns": json.dumps({"id": ["run_id", "study", "scenario", "tracker", "seed"],
                                          "params": params, "metrics": metrics,
                                          "range_bins": ["0-30", "30-50", "50-inf"]})}
    path.mkdir(parents=True, exist_ok=True)
    pq.write_table(table.replace_schema_metadata(meta), path / "results.parquet")
    return recs
