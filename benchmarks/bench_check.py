"""Guard the benchmarks' figures: a quick subset, compared with the committed ones (issue 29).

    .venv/bin/python benchmarks/bench_check.py            # `make bench-check`: measure, compare
    .venv/bin/python benchmarks/bench_check.py --record   # `make bench-record`: measure, write
                                                          #   benchmarks/figures.json
    .venv/bin/python benchmarks/bench_check.py --markdown # also print the figures as a table

The quick subset (about 1 minute of CPU on the 2-core machine of docs/benchmarks.md):
  tracker   Tracker.step and robmot.track_sequence over the real CasA detections (6,949
            frames; bench_tracker.py's loads), and their ratio
  run       parked_drift, 300 frames, no truth cache (bench_run.py): the whole run, and the
            sensor's and the metrics' stage time against the tracker's in the same runs
  sensor    SensorModel.observe, 50 vehicles × 300 frames, 4 buildings (bench_sensor.py)
  study     every 50th run of bench_study.py's 1,000-run study (20 runs, 2 workers, cached
            truth), through run_study: CPU of the driver and its workers a run
  startup   one `robmot --help` process and one `python -c "import robmot"` process

Every time figure is the median of repeats of the CPU time the work took (the process's own,
plus its children's for the study and the processes): on a shared machine CPU time moves
much less with the load than wall time does (wall times are printed, never compared). The
ratios are two figures of the same runs, so a loaded or a slower machine changes both.

The check fails (exit 1) when a figure is more than 1.5x its committed value (all figures are
lower-is-better). The committed file names the machine kind (CPU model, cores, Python): on
another kind only the ratios are compared, and it says so. The load average at the start and
the end is printed and recorded; at a load above the core count the CPU-time figures read
10-30 % high (shared caches), well inside the 1.5x bar.
"""
from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

BENCH = Path(__file__).resolve().parent
REPO = BENCH.parent
FIGURES = BENCH / "figures.json"
SLOWER = 1.5          # fail above this factor on a figure


# ----------------------------------------------------------------------------------------
# the comparison (tests/benchmarks/test_bench_check.py)

def machine_kind() -> dict[str, Any]:
    sys.path.insert(0, str(BENCH))
    from bench_tracker import cpu_model  # here: loads numpy (the comparison's tests need none)

    return {"cpu": cpu_model(), "cores": os.cpu_count(), "python": platform.python_version()}


def same_kind(a: dict[str, Any], b: dict[str, Any]) -> bool:
    """Same CPU model, core count and Python minor version."""
    def minor(v: str) -> str:
        return ".".join(str(v).split(".")[:2])
    return (a.get("cpu") == b.get("cpu") and a.get("cores") == b.get("cores")
            and minor(a.get("python", "")) == minor(b.get("python", "")))


def compare(recorded: dict[str, Any], measured: dict[str, Any],
            factor: float = SLOWER) -> tuple[list[dict[str, Any]], bool]:
    """(rows, ok): each measured figure against the recorded one.

    recorded and measured are {"machine": {...}, "figures": {name: {"value", "unit"}}}. A time
    figure (unit "s") is compared only on the same machine kind, a ratio (unit "x") always; a
    figure fails when it is more than `factor` times its recorded value. A figure missing on
    either side is listed and does not fail the check."""
    same = same_kind(recorded.get("machine", {}), measured.get("machine", {}))
    rows, ok = [], True
    old, new = recorded.get("figures", {}), measured.get("figures", {})
    for name in sorted(set(old) | set(new)):
        row: dict[str, Any] = {"name": name, "recorded": old.get(name, {}).get("value"),
                               "now": new.get(name, {}).get("value"),
                               "unit": (new.get(name) or old.get(name))["unit"]}
        if name not in old or name not in new:
            row["verdict"] = "not recorded" if name not in old else "not measured"
        elif row["unit"] == "s" and not same:
            row["verdict"] = "other machine kind: not compared"
        else:
            ref, now = float(row["recorded"]), float(row["now"])
            row["factor"] = now / ref if ref > 0 else float("inf")
            row["verdict"] = "SLOWER" if row["factor"] > factor else "ok"
            ok = ok and row["verdict"] == "ok"
        rows.append(row)
    return rows, ok


def format_rows(rows: list[dict[str, Any]]) -> str:
    def fig(v: Any, unit: str) -> str:
        return "–" if v is None else (f"{v * 1000:.1f} ms" if unit == "s" else f"{v:.3f}x")
    lines = [f"{'figure':34s} {'recorded':>11s} {'now':>11s} {'now/rec':>8s}  verdict"]
    for r in rows:
        f = f"{r['factor']:.2f}" if "factor" in r else ""
        lines.append(f"{r['name']:34s} {fig(r['recorded'], r['unit']):>11s} "
                     f"{fig(r['now'], r['unit']):>11s} {f:>8s}  {r['verdict']}")
    return "\n".join(lines)


# ----------------------------------------------------------------------------------------
# the measurements

def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _cpu() -> float:
    return time.process_time() + _children_cpu()


def _median_of(fn: Callable[[], Any], repeats: int) -> tuple[float, float, list[Any]]:
    """(median CPU s, median wall s, results) of `repeats` calls after one untimed call."""
    fn()
    cpu, wall, res = [], [], []
    for _ in range(repeats):
        c0, w0 = _cpu(), time.perf_counter()
        res.append(fn())
        wall.append(time.perf_counter() - w0)
        cpu.append(_cpu() - c0)
    return statistics.median(cpu), statistics.median(wall), res


def bench_tracker(repeats: int) -> dict[str, Any]:
    sys.path.insert(0, str(BENCH))
    from bench_tracker import DEFAULT_CASA, load_arrays, load_frames

    from robmot import preset, track_sequence
    from robmot.tracker import Tracker

    config = preset("casa")
    seqs, arrays = load_frames(DEFAULT_CASA), load_arrays(DEFAULT_CASA)

    def step() -> None:
        for frames in seqs:
            tracker = Tracker(config)
            for dets in frames:
                tracker.step(dets)

    def sequence() -> None:
        for frame, xyz, lwh, yaw, score, n in arrays:
            track_sequence(frame, xyz, lwh, yaw, score, config, n_frames=n)

    # alternated, so that a change of load hits both
    step(), sequence()
    s_cpu, q_cpu = [], []
    for _ in range(repeats):
        c0 = _cpu()
        step()
        c1 = _cpu()
        sequence()
        s_cpu.append(c1 - c0)
        q_cpu.append(_cpu() - c1)
    s, q = statistics.median(s_cpu), statistics.median(q_cpu)
    ratio = statistics.median(a / b for a, b in zip(s_cpu, q_cpu, strict=True))
    n = sum(len(f) for f in seqs)
    return {
        "tracker.step_casa": (s, "s", f"Tracker.step over CasA's {n} frames"),
        "tracker.sequence_casa": (q, "s", f"track_sequence over CasA's {n} frames"),
        "tracker.step_per_sequence": (ratio, "x",
                                      "Tracker.step / track_sequence, same passes"),
    }


def bench_run(repeats: int) -> dict[str, Any]:
    from sim.run.runner import run_scenario
    from sim.run.scenario import load_scenario

    scenario = load_scenario("parked_drift", [])
    cpu, wall, res = _median_of(lambda: run_scenario(scenario, use_cache=False).timings, repeats)
    med = {k: statistics.median(t[k] for t in res) for k in ("sensor", "tracker", "metrics")}
    return {
        "run.parked_drift": (cpu, "s", f"parked_drift, {scenario.n_frames} frames, no cache "
                                       f"(wall {wall:.2f} s)"),
        "run.sensor_per_tracker": (med["sensor"] / med["tracker"], "x",
                                   "the run's sensor stage / its tracker stage"),
        "run.metrics_per_tracker": (med["metrics"] / med["tracker"], "x",
                                    "the run's metrics stage / its tracker stage"),
    }


def bench_sensor(repeats: int) -> dict[str, Any]:
    sys.path.insert(0, str(BENCH))
    from bench_sensor import run, scene

    truth, buildings = scene(50, 300)
    cpu, wall, _ = _median_of(lambda: run(truth, buildings, "casa"), repeats)
    return {"sensor.observe_50x300": (cpu, "s", f"SensorModel.observe, 50 vehicles × 300 "
                                                f"frames (wall {wall:.2f} s)")}


def bench_study(every: int = 50) -> dict[str, Any]:
    import dataclasses

    sys.path.insert(0, str(BENCH))
    from bench_study import STUDY

    from sim.study import run_study, study_from_dict

    full = study_from_dict(STUDY)
    study = dataclasses.replace(full, runs=full.runs[::every])
    with tempfile.TemporaryDirectory(prefix="bench_check_") as tmp:
        # the first pass warms the truth cache (and the workers' numba caches), untimed
        run_study(study, Path(tmp) / "warm", workers=2, progress=False)
        c0, w0 = _cpu(), time.perf_counter()
        out = run_study(study, Path(tmp) / "out", workers=2, progress=False)
        wall, cpu = time.perf_counter() - w0, _cpu() - c0
    n = len(study.runs)
    assert out.ran == n and out.failed == 0, out
    return {"study.cpu_per_run": (cpu / n, "s", f"{n} runs of bench_study.py's study, 2 "
                                                f"workers, cached truth, CPU a run (wall "
                                                f"{wall:.1f} s, {n / wall:.2f} runs/s)")}


def bench_startup(repeats: int) -> dict[str, Any]:
    def proc(code: str) -> Callable[[], None]:
        return lambda: subprocess.run([sys.executable, "-c", code], check=True, cwd=REPO,
                                      stdout=subprocess.DEVNULL)

    cli = proc("import sys; from sim.cli import main; sys.argv = ['robmot', '--help']; "
               "sys.exit(main())")
    n = max(3, repeats // 2)
    c_cli, w_cli, _ = _median_of(cli, n)
    c_imp, w_imp, _ = _median_of(proc("import robmot"), n)
    return {"startup.robmot_help": (c_cli, "s", f"a `robmot --help` process (wall {w_cli:.2f} s)"),
            "startup.import_robmot": (c_imp, "s", f"a `python -c 'import robmot'` process "
                                                  f"(wall {w_imp:.2f} s)")}


GROUPS: dict[str, Callable[[int], dict[str, Any]]] = {
    "tracker": bench_tracker, "run": bench_run, "sensor": bench_sensor,
    "study": lambda _r: bench_study(), "startup": bench_startup}


def measure(groups: list[str], repeats: int) -> dict[str, Any]:
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    figures: dict[str, Any] = {}
    for g in groups:
        g0 = time.perf_counter()
        for name, (value, unit, what) in GROUPS[g](repeats).items():
            figures[name] = {"value": round(value, 6), "unit": unit, "what": what}
        print(f"  {g}: {time.perf_counter() - g0:.1f} s", flush=True)
    import numpy

    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO,
                            capture_output=True, text=True).stdout.strip()
    return {"machine": {**machine_kind(), "numpy": numpy.__version__},
            "recorded": dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC"),
            "commit": commit or None, "repeats": repeats,
            "load": [round(load0, 1), round(os.getloadavg()[0], 1)],
            "seconds": round(time.perf_counter() - t0, 1), "figures": figures}


def markdown(measured: dict[str, Any]) -> str:
    m = measured["machine"]
    lines = [f"Measured {measured['recorded']} on {m['cpu']} ({m['cores']} cores), Python "
             f"{m['python']}, numpy {m['numpy']}, load average {measured['load'][0]} → "
             f"{measured['load'][1]}, commit {measured['commit']}; medians of "
             f"{measured['repeats']} (`make bench-check`):", "",
             "| figure | what | value |", "|---|---|---|"]
    for name, f in measured["figures"].items():
        v = f"{f['value'] * 1000:.1f} ms CPU" if f["unit"] == "s" else f"{f['value']:.2f}×"
        lines.append(f"| `{name}` | {f['what']} | {v} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--record", action="store_true", help=f"write {FIGURES.relative_to(REPO)}")
    ap.add_argument("--figures", type=Path, default=FIGURES, help="the committed figures")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--only", action="append", choices=sorted(GROUPS), metavar="GROUP",
                    help=f"measure these groups only ({', '.join(GROUPS)}); repeatable")
    ap.add_argument("--markdown", action="store_true", help="print the figures as a table")
    a = ap.parse_args(argv)
    sys.path.insert(0, str(REPO))
    kind = machine_kind()
    print(f"machine: {kind['cpu']}, {kind['cores']} cores, Python {kind['python']}; "
          f"load average {os.getloadavg()[0]:.1f}")
    recorded = None
    if not a.record:
        try:
            recorded = json.loads(a.figures.read_text())
        except (OSError, ValueError) as exc:
            print(f"error: {a.figures}: {exc} (write it with --record)", file=sys.stderr)
            return 2
        if not same_kind(recorded["machine"], kind):
            r = recorded["machine"]
            print(f"note: {a.figures.name} was recorded on another machine kind ({r['cpu']}, "
                  f"{r['cores']} cores, Python {r['python']}): only the ratios are compared")
    measured = measure(a.only or list(GROUPS), a.repeats)
    print(f"measured in {measured['seconds']} s; load average {measured['load'][0]} at the "
          f"start, {measured['load'][1]} at the end")
    if a.markdown:
        print(markdown(measured))
    if a.record:
        a.figures.write_text(json.dumps(measured, indent=1, ensure_ascii=False) + "\n")
        print(f"wrote {a.figures}")
        return 0
    assert recorded is not None
    if a.only:      # a subset: compare only what was measured
        recorded = {**recorded, "figures": {k: v for k, v in recorded["figures"].items()
                                            if k in measured["figures"]}}
    rows, ok = compare(recorded, measured)
    print(f"against {a.figures.name} (recorded {recorded.get('recorded')}, load "
          f"{recorded.get('load')}, commit {recorded.get('commit')}):")
    print(format_rows(rows))
    print("PASS" if ok else f"FAIL: a figure is more than {SLOWER:g}x its recorded value")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
