"""Speed of the simulator truth sources: SUMO (libsumo) and highway-env.

    .venv/bin/python benchmarks/bench_sources.py                 # both, default sizes
    .venv/bin/python benchmarks/bench_sources.py --only sumo --frames 2000 --check

Targets: SUMO truth >= 500 steps/s with ~100 vehicles; highway-env >= 60 steps/s with 30.
A step is one truth frame (dt = 0.1 s of simulated time) as `TruthSource.frames()` yields
it: the simulator's own step plus the conversion to a TruthFrame. Start-up (netconvert
cache, SUMO load, warm-up, gymnasium.make/reset) is excluded and reported separately. Each
source runs `--repeats` times; per-step wall times are pooled and the median is reported
(steps/s = 1 / median), with the 10th-90th percentile spread, since the machine is shared.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

TOWN = ROOT / "scenarios" / "sumo_town_occlusion.yaml"
SUMO_TARGET, HIGHWAY_TARGET = 500.0, 60.0  # [steps/s]


def sumo_settings() -> dict:
    """The town grid with its background demand scaled up until ~100 vehicles drive, and an
    ego that circles a block (so it never leaves, however long the run)."""
    return {
        "network": {"nodes": "sumo/town/town.nod.xml", "edges": "sumo/town/town.edg.xml"},
        "routes": ["sumo/town/town_occlusion.rou.xml", "sumo/town/bench_ego.rou.xml"],
        "additional": ["sumo/town/vtypes.add.xml", "sumo/town/town.poly.xml"],
        "ego": "loop_ego", "warmup": 30.0,
        "sumo_options": ["--scale", "6"],
    }


def highway_settings() -> dict:
    return {"env": "highway-v0", "config": {"lanes_count": 4, "vehicles_count": 30},
            "classes": {"truck": {"fraction": 0.15}, "van": {"fraction": 0.10}}}


def time_source(make, n_frames: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Per-step wall times [s] and vehicle counts after the first frame, and start-up [s]."""
    src = make(n_frames)
    t0 = time.perf_counter()
    gen = src.frames()
    first = next(gen)
    startup = time.perf_counter() - t0
    dts, counts = [], [len(first)]
    t = time.perf_counter()
    for f in gen:
        now = time.perf_counter()
        dts.append(now - t)
        counts.append(len(f))
        t = now
    return np.array(dts), np.array(counts[1:]), startup


def bench(name: str, make, n_frames: int, repeats: int, target: float) -> dict:
    all_dt, all_n, starts = [], [], []
    for _ in range(repeats):
        dt, n, s = time_source(make, n_frames)
        all_dt.append(dt)
        all_n.append(n)
        starts.append(s)
    dt, n = np.concatenate(all_dt), np.concatenate(all_n)
    med = float(np.median(dt))
    res = {
        "source": name,
        "frames_per_run": n_frames,
        "repeats": repeats,
        "vehicles_median": float(np.median(n)),
        "vehicles_min": int(n.min()),
        "vehicles_max": int(n.max()),
        "step_ms_median": 1e3 * med,
        "step_ms_p10_p90": [
            1e3 * float(np.percentile(dt, 10)),
            1e3 * float(np.percentile(dt, 90)),
        ],
        "steps_per_s_median": 1.0 / med,
        "steps_per_s_overall": float(len(dt) / dt.sum()),
        "startup_s_median": float(np.median(starts)),
        "target_steps_per_s": target,
    }
    res["meets_target"] = res["steps_per_s_median"] >= target
    return res


def machine() -> dict:
    info = {"python": platform.python_version(), "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(), "cpus": os.cpu_count()}
    try:
        with open("/proc/cpuinfo") as f:
            models = [ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name")]
        if models:
            info["cpu_model"] = models[0]
    except OSError:
        pass
    if hasattr(os, "getloadavg"):
        info["load_avg_1_5_15"] = [round(x, 2) for x in os.getloadavg()]
    from importlib.metadata import version

    for pkg in ("eclipse-sumo", "libsumo", "highway-env", "gymnasium", "numpy"):
        try:
            info[pkg] = version(pkg)
        except Exception:
            info[pkg] = "not installed"
    return info


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=("sumo", "highway"), help="run one source only")
    ap.add_argument("--frames", type=int, default=1000, help="frames per run (highway: half)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", type=Path, help="also write the results here")
    ap.add_argument("--check", action="store_true", help="exit 1 if a target is missed")
    args = ap.parse_args(argv)

    from sim.truth.highway import make_source as make_highway
    from sim.truth.sumo import make_source as make_sumo

    results = []
    if args.only in (None, "sumo"):
        mk = lambda n: make_sumo(sumo_settings(), where=str(TOWN), seed=0, dt=0.1, n_frames=n)  # noqa: E731
        results.append(
            bench("sumo (libsumo, town grid)", mk, args.frames, args.repeats, SUMO_TARGET)
        )
    if args.only in (None, "highway"):
        mk = lambda n: make_highway(highway_settings(), where="bench", seed=0, dt=0.1, n_frames=n)  # noqa: E731
        results.append(
            bench(
                "highway-env (highway-v0)",
                mk,
                max(50, args.frames // 2),
                args.repeats,
                HIGHWAY_TARGET,
            )
        )

    m = machine()
    print("machine: " + ", ".join(f"{k}={v}" for k, v in m.items()))
    for r in results:
        lo, hi = r["step_ms_p10_p90"]
        print(
            f"{r['source']}: {r['steps_per_s_median']:.0f} steps/s median "
            f"({r['step_ms_median']:.2f} ms/step, p10-p90 {lo:.2f}-{hi:.2f} ms; overall "
            f"{r['steps_per_s_overall']:.0f} steps/s) with {r['vehicles_median']:.0f} vehicles "
            f"[{r['vehicles_min']}-{r['vehicles_max']}], start-up {r['startup_s_median']:.2f} s; "
            f"target {r['target_steps_per_s']:.0f}: {'ok' if r['meets_target'] else 'MISSED'}"
        )
    if args.json:
        args.json.write_text(json.dumps({"machine": m, "results": results}, indent=2) + "\n")
    return 1 if args.check and not all(r["meets_target"] for r in results) else 0


if __name__ == "__main__":
    sys.exit(main())
