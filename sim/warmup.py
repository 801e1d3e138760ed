"""Compile the numba kernels once, so first runs are fast.

    python -m sim.warmup

`make setup` runs it after installing. It
  1. builds the tracker's ahead-of-time module (robmot/_aot.py) unless it is already built
     from the current sources: with it, a process starts tracking without numba's ~0.5 s
     start-up. When it cannot be built (no C compiler), the JIT is used and this says so;
  2. in a fresh process, runs a short scenario and compiles the metrics' kernels, which
     writes the machine code of the sensor's (the visibility's, sim/sensor/visibility.py, and
     the fitted detector's, sim/sensor/kernels.py: the scenario's profile draws every stage)
     and the metrics' kernels to __pycache__ (numba's JIT: they always use it). When the
     module has to be built, this process runs at the same
     time as the build (the two are independent: on 2 cores the wait is the longer of the
     two, not their sum) and tracks the short scenario with the oracle, so that it does not
     compile the tracker's JIT; when the module is not usable in the end, a short sequence on
     the tracker's JIT follows, which processes then use. With the module built, the tracker's
     JIT is not compiled here (the larger part of a first setup's compiling, for the same
     kernels the module has): a process that asks for it (ROBMOT_KERNELS=jit, the tests of the
     kernels' parts) compiles it on first use.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv in (["--jit"], ["--jit", "--testbed"]):
        return _jit(testbed_only=argv == ["--jit", "--testbed"])
    from robmot import _kernels  # start-up: loads numpy

    t0 = time.perf_counter()
    aot, why = _kernels.ahead_of_time()
    # a fresh process: this one cannot load a module rebuilt after it imported a stale one
    jit = [sys.executable, "-m", "sim.warmup", "--jit"]
    if aot is not None:
        print("robmot: ahead-of-time kernels are up to date")
        return subprocess.run(jit, check=False).returncode
    from robmot import _aot  # start-up: loads numpy, scipy, numba, yaml

    print(f"robmot: building the ahead-of-time kernels ({why}), and at the same time the "
          "testbed's JIT kernels")
    testbed = subprocess.Popen([*jit, "--testbed"])
    try:
        _aot.main()          # prints its outcome; a failure leaves the JIT in use
    finally:
        code = testbed.wait()
    if code == 0 and _aot_usable():
        print(f"robmot: kernels compiled in {time.perf_counter() - t0:.1f} s")
        return 0
    # the module did not build (or does not load): the tracker's JIT, in a fresh process
    return subprocess.run(jit, check=False).returncode or code


def _aot_usable() -> bool:
    code = "from robmot import _kernels; raise SystemExit(_kernels.ahead_of_time()[0] is None)"
    return subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


def _jit(testbed_only: bool = False) -> int:
    """Compile the testbed's kernels (and the tracker's JIT when its ahead-of-time module is
    not usable); testbed_only: the testbed's alone, tracking with the oracle (which uses no
    tracker kernel), while the module is being built."""
    t0 = time.perf_counter()
    from robmot import _kernels  # start-up: loads numpy

    tracker_jit = not testbed_only and _kernels.ahead_of_time()[0] is None
    if tracker_jit:
        os.environ["ROBMOT_KERNELS"] = "jit"
    import numpy as np  # start-up: loads numpy

    # start-up: loads numpy, scipy, numba, yaml
    from robmot import preset, track_sequence
    from sim.metrics.core import compile_kernels as compile_metric_kernels
    from sim.run.runner import run_scenario
    from sim.run.scenario import load_scenario

    run_scenario(load_scenario("parked_drift", ["duration=1.0"]), use_cache=False,
                 tracker="oracle" if testbed_only else None)
    compile_metric_kernels()
    if tracker_jit:
        rng = np.random.default_rng(0)
        track_sequence(np.repeat(np.arange(5), 4), rng.normal(0, 5, (20, 3)), np.ones((20, 3)),
                       np.zeros(20), rng.uniform(0, 5, 20), preset("casa"), backend="numba")
    which = ("sensor, metrics and tracker" if tracker_jit else "sensor and metrics" if testbed_only
             else "sensor and metrics; the tracker's are ahead of time")
    print(f"numba JIT kernels ({which}) compiled and cached in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
