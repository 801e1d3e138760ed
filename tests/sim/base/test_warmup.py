"""sim/warmup.py's testbed-only pass (run beside the ahead-of-time build): it compiles the
sensor's and the metrics' kernels without touching the tracker's JIT."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]

CHILD = """
import sys
import sim.warmup as w
code = w._jit(testbed_only=True)
print("tracker-jit-imported", "robmot._fast" in sys.modules, "code", code)
"""


def test_testbed_only_pass_leaves_the_tracker_jit_alone():
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    env.pop("ROBMOT_KERNELS", None)
    out = subprocess.run([sys.executable, "-c", CHILD], cwd=REPO, env=env, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert "numba JIT kernels (sensor and metrics) compiled and cached" in out.stdout
    assert out.stdout.strip().splitlines()[-1] == "tracker-jit-imported False code 0"
