"""Compile the numba kernels once, so first runs are fast.

    python -m sim.warmup

`make setup` runs it after installing. It
  1. runs a short scenario and a short sequence on numba's JIT, which writes the machine code
     of the sensor, tracker and metrics kernels to __pycache__ (the JIT is what a process uses
     when the ahead-of-time module is missing or stale, and the sensor and metrics always use
     it);
  2. builds the tracker's ahead-of-time module (robmot/_aot.py) unless it is already built
     from the current sources: with it, a process starts tracking without numba's ~0.5 s
     start-up. When it cannot be built (no C compiler), the JIT is used and this says so.
"""
from __future__ import annotations

import os
import time


def main() -> int:
    t0 = time.perf_counter()
    os.environ["ROBMOT_KERNELS"] = "jit"
    import numpy as np

    from robmot import preset, track_sequence
    from sim.metrics.core import compile_kernels as compile_metric_kernels
    from sim.runner import run_scenario
    from sim.scenario import load_scenario

    run_scenario(load_scenario("parked_drift", ["duration=1.0"]), use_cache=False)
    compile_metric_kernels()
    rng = np.random.default_rng(0)
    track_sequence(np.repeat(np.arange(5), 4), rng.normal(0, 5, (20, 3)), np.ones((20, 3)),
                   np.zeros(20), rng.uniform(0, 5, 20), preset("casa"), backend="numba")
    print(f"numba JIT kernels compiled and cached in {time.perf_counter() - t0:.1f} s")
    del os.environ["ROBMOT_KERNELS"]

    from robmot import _aot, _kernels

    aot, why = _kernels.ahead_of_time()
    if aot is not None:
        print("robmot: ahead-of-time kernels are up to date")
        return 0
    print(f"robmot: building the ahead-of-time kernels ({why})")
    _aot.main()          # prints its outcome; a failure leaves the JIT in use
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
