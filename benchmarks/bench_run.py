"""End-to-end speed of one scripted scenario: truth, sensor + noise, tracker, metrics.

    .venv/bin/python benchmarks/bench_run.py                      # parked_drift, 300 frames
    .venv/bin/python benchmarks/bench_run.py dense_traffic --set duration=30 --repeat 7 --write

Targets: a 300-frame scripted scenario end to end in <= 2 s (issue 3); the metrics at most twice
the tracker's time, the sensor at most the tracker's (issue 29). The truth is recomputed every
repeat (no cache), so the truth stage is the real cost of the scripted source. One warm-up run
first (imports, numba compilation), then the median of --repeat runs per stage.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sim.run.runner import run_scenario  # noqa: E402
from sim.run.scenario import load_scenario  # noqa: E402

STAGES = ("truth", "sensor", "tracker", "metrics", "write", "total")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("scenario", nargs="?", default="parked_drift")
    p.add_argument("--set", action="append", default=[], dest="overrides", metavar="KEY=VALUE")
    p.add_argument("--tracker", default=None)
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--write", action="store_true", help="also write the run folder (timed)")
    args = p.parse_args(argv)
    scenario = load_scenario(args.scenario, args.overrides)
    with tempfile.TemporaryDirectory() as tmp:
        def once(i):
            out = Path(tmp) / f"run{i}" if args.write else None
            return run_scenario(scenario, out_dir=out, tracker=args.tracker, use_cache=False)

        warm = once(0)
        runs = [once(i + 1).timings for i in range(args.repeat)]
    n_boxes = sum(len(f) for f in warm.truth)
    n_dets = sum(len(f.detections) for f in warm.sensor)
    print(
        f"{scenario.name}: {scenario.n_frames} frames, {n_boxes} truth boxes, "
        f"{n_dets} detections, "
        f"tracker {warm.tracker_name}; median of {args.repeat} runs after one warm-up"
    )
    for stage in STAGES:
        vals = [t[stage] for t in runs if stage in t]
        if vals:
            med = statistics.median(vals)
            print(
                f"  {stage:8s} {med * 1000:9.1f} ms   "
                f"(min {min(vals) * 1000:.1f}, max {max(vals) * 1000:.1f})"
            )
    total = statistics.median(t["total"] - t.get("write", 0.0) for t in runs)
    verdict = "OK" if total <= 2.0 else "OVER"
    print(f"end to end without writing: {total:.3f} s ({scenario.n_frames / total:.0f} frames/s) "
          f"— target <= 2 s for 300 frames: {verdict}")
    ratio = (statistics.median(t["metrics"] for t in runs)
             / statistics.median(t["tracker"] for t in runs))
    print(f"metrics / tracker: {ratio:.2f}x — target <= 2x: {'OK' if ratio <= 2.0 else 'OVER'}")
    ratio = (statistics.median(t["sensor"] for t in runs)
             / statistics.median(t["tracker"] for t in runs))
    print(f"sensor / tracker: {ratio:.2f}x — target <= 1x: {'OK' if ratio <= 1.0 else 'OVER'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
