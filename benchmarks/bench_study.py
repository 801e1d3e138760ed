"""Study throughput: a 1,000-run scripted study with cached truth (issue 6: <= 10 min on 2 cores).

    .venv/bin/python benchmarks/bench_study.py [--workers 2] [--slice 10] [--executor local]

The study: prolonged_occlusion and ghost_storm (scripted, 200 frames each) × 4 trackers
(robmot, robmot-no-dt, robmot-no-validity, oracle) × 5 noise σ scales × 25 seeds = 1,000
runs. The truth cache is warmed first (not timed: "with cached truth"); then the runs are
timed end to end through `run_study` into a temporary folder (executor start-up, chunking,
per-run records and the Parquet table included). `--slice K` runs every K-th run of the
expansion (a representative mix of scenarios, trackers, σ and seeds) and extrapolates the
1,000-run time from the measured rate; `--slice 1` runs all 1,000.
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sim.study import run_study, study_from_dict  # noqa: E402
from sim.study.driver import _warm  # noqa: E402
from sim.study.executors import Context, make_executor  # noqa: E402

STUDY = {
    "name": "bench_1000",
    "scenarios": ["prolonged_occlusion", "ghost_storm"],
    "trackers": ["robmot", "robmot-no-dt", "robmot-no-validity", "oracle"],
    "seeds": {"count": 25, "start": 0},
    "grid": {"noise.sigma_scale": [0.5, 1.0, 1.5, 2.0, 3.0]},
}
TARGET_S = 60.0    # issue 29: 1,000 runs in <= 60 s on 2 cores (issue 6 had 600 s)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--slice", type=int, default=10, metavar="K",
                    help="run every K-th run and extrapolate (1: all 1,000)")
    ap.add_argument("--executor", choices=("local", "ray"), default="local")
    args = ap.parse_args()

    t0 = time.perf_counter()
    full = study_from_dict(STUDY)
    expand_s = time.perf_counter() - t0
    assert len(full.runs) == 1000, len(full.runs)
    study = dataclasses.replace(full, runs=full.runs[::args.slice])
    n = len(study.runs)

    # warm the truth cache for every run (untimed: the benchmark is "with cached truth")
    ex = make_executor("local", Context(full.scenario_files), args.workers)
    try:
        warm_s = _warm(full, list(full.runs), ex, progress=False)
    finally:
        ex.close()

    with tempfile.TemporaryDirectory(prefix="bench_study_") as tmp:
        t1 = time.perf_counter()
        out = run_study(study, Path(tmp) / "out", executor=args.executor,
                        workers=args.workers, progress=False)
        wall = time.perf_counter() - t1
    assert out.ran == n and out.failed == 0, out
    overhead = wall - out.run_s           # executor start-up, warm-up check, table
    est_1000 = overhead + 1000 / out.rate
    scale = "measured" if n == 1000 else f"extrapolated from {n} runs (every {args.slice}th)"
    print(f"study expansion + validation of 1,000 runs: {expand_s:.2f} s; "
          f"truth warm-up (untimed): {warm_s:.1f} s")
    print(f"{n} runs on {out.workers} {args.executor} workers: {wall:.1f} s wall "
          f"({out.rate:.2f} runs/s while running, {overhead:.1f} s start-up + table)")
    print(f"1,000 runs: {est_1000:.0f} s ({scale}); target <= {TARGET_S:.0f} s: "
          f"{'PASS' if est_1000 <= TARGET_S else 'FAIL'}")
    return 0 if est_1000 <= TARGET_S else 1


if __name__ == "__main__":
    sys.exit(main())
