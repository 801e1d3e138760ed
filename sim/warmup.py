"""Compile and cache the numba kernels (tracker, sensor) once, so first runs are fast.

    python -m sim.warmup

`make setup` runs it after installing; numba writes the machine code to __pycache__.
"""
from __future__ import annotations

import time


def main() -> int:
    t0 = time.perf_counter()
    from sim.runner import run_scenario
    from sim.scenario import load_scenario

    run_scenario(load_scenario("parked_drift", ["duration=1.0"]), use_cache=False)
    print(f"numba kernels compiled and cached in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
