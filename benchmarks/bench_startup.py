"""Start-up cost of the tracker's compiled kernels: the ahead-of-time module vs numba's JIT.

numba.pycc, which builds robmot/_fast_aot.*.so, is pending deprecation upstream; this measures
what its exit would cost (docs/tracker.md, "Backends: why numba.pycc, and its exit").

One fresh Python process per measurement, modes alternated (A B C A B C ...), each process:
import robmot, then track a small synthetic sequence (100 frames, 10 cars) with
`robmot.track_sequence` and `Tracker.step`, timing inside the process
  import     `import robmot` (lazy: the kernels are not loaded yet)
  first      the first track_sequence call: loads (aot) or loads/compiles (jit) the kernels
  step       the first Tracker.step call after it (the step kernel)
  process    the whole subprocess, interpreter start included (timed outside)

Modes
  aot        ROBMOT_KERNELS=aot: the ahead-of-time module (`make kernels` builds it)
  jit-warm   ROBMOT_KERNELS=jit with numba's on-disk cache filled (the second run onward)
  jit-cold   ROBMOT_KERNELS=jit with an empty NUMBA_CACHE_DIR: the first run on a machine

Run:  .venv/bin/python benchmarks/bench_startup.py [--repeats 5]
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

CHILD = r"""
import json, time
t0 = time.perf_counter()
import numpy as np
import robmot
t1 = time.perf_counter()
rng = np.random.default_rng(0)
n_f, n_c = 100, 10
frame = np.repeat(np.arange(n_f), n_c)
xyz = np.zeros((n_f * n_c, 3))
xyz[:, 0] = np.tile(np.arange(n_c) * 8.0, n_f) + 0.1 * frame + rng.normal(0, 0.1, n_f * n_c)
xyz[:, 1] = rng.normal(0, 0.1, n_f * n_c)
lwh = np.tile([4.0, 1.8, 1.5], (n_f * n_c, 1))
yaw = np.zeros(n_f * n_c)
score = np.full(n_f * n_c, 5.0)
cfg = robmot.preset("casa")
rows = robmot.track_sequence(frame, xyz, lwh, yaw, score, cfg)
t2 = time.perf_counter()
tr = robmot.Tracker(cfg)
tr.step(robmot.Detections(xyz=xyz[:n_c], lwh=lwh[:n_c], yaw=yaw[:n_c], score=score[:n_c]))
t3 = time.perf_counter()
from robmot._kernels import kernels
print(json.dumps({"import": t1 - t0, "first": t2 - t1, "step": t3 - t2,
                  "origin": kernels().origin, "rows": len(rows)}))
"""


def run(mode: str, cache_dir: str) -> dict:
    env = dict(os.environ)
    env["ROBMOT_KERNELS"] = "aot" if mode == "aot" else "jit"
    if mode == "jit-cold":
        env["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="numba-cold-")
    else:
        env["NUMBA_CACHE_DIR"] = cache_dir
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", CHILD], env=env, cwd=ROOT, check=True,
                         capture_output=True, text=True).stdout
    r = json.loads(out.strip().splitlines()[-1])
    r["process"] = time.perf_counter() - t0
    if r["origin"] != ("aot" if mode == "aot" else "jit"):
        raise SystemExit(f"bench_startup: mode {mode} ran {r['origin']} kernels "
                         "(build the ahead-of-time module first: make kernels)")
    return r


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5, help="processes per mode (default 5)")
    args = ap.parse_args()
    modes = ("aot", "jit-warm", "jit-cold")
    warm = tempfile.mkdtemp(prefix="numba-warm-")
    run("jit-warm", warm)                           # fill the warm cache, untimed
    got: dict[str, list[dict]] = {m: [] for m in modes}
    for i in range(args.repeats):
        for m in modes:
            got[m].append(run(m, warm))
            print(f"\r{i + 1}/{args.repeats} {m}   ", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    keys = ("import", "first", "step", "process")
    print(f"median of {args.repeats} processes [s]; load average "
          f"{os.getloadavg()[0]:.2f}")
    print("| mode | " + " | ".join(keys) + " |")
    print("|---|" + "---|" * len(keys))
    for m in modes:
        med = {k: statistics.median(r[k] for r in got[m]) for k in keys}
        print(f"| {m} | " + " | ".join(f"{med[k]:.3f}" for k in keys) + " |")


if __name__ == "__main__":
    main()
