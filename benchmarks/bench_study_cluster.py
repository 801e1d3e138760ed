"""A 10,000-run study on a two-node Ray cluster of this machine, one node killed mid-study.

    python benchmarks/bench_study_cluster.py              # 10,000 runs, node 2 killed at 30 %
    python benchmarks/bench_study_cluster.py --seeds 25 --check-every 1   # 1,000 runs, all checked

The cluster is started as on real machines, `ray start --head` then `ray start --address`, one
CPU per node (sim.study.local_cluster); the study runs through the CLI, `robmot study STUDY
--out DIR --executor ray --address ADDR`. When --kill-at of the runs have a record, the second
node's raylet and workers are SIGKILLed; the study goes on on the head node (Ray resubmits the
lost chunks), or, if it stops with failed runs, the same command is started again and resumes.
Then: exactly one record per run (none lost, none twice), and every --check-every-th row of
the table equal, value for value (all columns but the measured wall_s), to the same runs done
by the local pool. The study: prolonged_occlusion and ghost_storm, 0.3 s each (3 frames) × 4
trackers × 5 noise σ scales × --seeds seeds (250: 10,000 runs).
"""
from __future__ import annotations

import argparse
import dataclasses
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pyarrow.compute as pc
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sim.study import load_study, read_table, run_study  # noqa: E402
from sim.study.local_cluster import LocalCluster  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


def study_dict(seeds: int, duration: float) -> dict:
    return {"name": "cluster_bench", "scenarios": ["prolonged_occlusion", "ghost_storm"],
            "trackers": ["robmot", "robmot-no-dt", "robmot-no-validity", "oracle"],
            "seeds": {"count": seeds, "start": 0},
            "grid": {"noise.sigma_scale": [0.5, 1.0, 1.5, 2.0, 3.0]},
            "set": {"duration": duration}}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=250, help="seeds (40 runs each)")
    ap.add_argument("--duration", type=float, default=0.3, help="seconds of each scene")
    ap.add_argument("--kill-at", type=float, default=0.3, metavar="F",
                    help="kill the second node when this share of runs is done (0: never)")
    ap.add_argument("--check-every", type=int, default=10, metavar="K",
                    help="compare every K-th run with the local pool (0: none)")
    ap.add_argument("--out", type=Path, default=None, help="study folder (default: temporary)")
    args = ap.parse_args()

    tmp = Path(tempfile.mkdtemp(prefix="bench_cluster_"))
    path = tmp / "cluster_bench.yaml"
    path.write_text(yaml.safe_dump(study_dict(args.seeds, args.duration), sort_keys=False))
    study = load_study(path)
    n = len(study.runs)
    out = args.out or tmp / "ray"
    cmd = [sys.executable, "-c", "import sys; from sim.cli import main; sys.exit(main())",
           "study", str(path), "--out", str(out), "--executor", "ray", "--no-report", "--quiet"]
    starts, killed_at = [], None
    with LocalCluster(nodes=2) as cluster:
        t0 = time.perf_counter()
        cluster.wait_for_nodes(2)
        print(f"2 nodes up in {time.perf_counter() - t0:.0f} s at {cluster.address}", flush=True)
        cmd += ["--address", cluster.address]
        t1 = time.perf_counter()
        proc = subprocess.Popen(cmd, cwd=REPO, env=cluster.env, stderr=subprocess.PIPE,
                                text=True)
        while args.kill_at and proc.poll() is None:
            done = sum(1 for _ in (out / "results.d").glob("*.json"))
            if done >= args.kill_at * n:
                killed_at = (done, time.perf_counter() - t1)
                cluster.kill_node(1)
                break
            time.sleep(0.5)
        _, err = proc.communicate()
        starts.append((proc.returncode, time.perf_counter() - t1, err.strip().splitlines()[-1:]))
        if proc.returncode == 1:            # lost chunks reported as failed: resume
            t2 = time.perf_counter()
            again = subprocess.run(cmd, cwd=REPO, env=cluster.env, stderr=subprocess.PIPE,
                                   text=True)
            starts.append((again.returncode, time.perf_counter() - t2,
                           again.stderr.strip().splitlines()[-1:]))
        wall = time.perf_counter() - t1
        alive = cluster.alive_nodes()
    for i, (rc, s, last) in enumerate(starts):
        print(f"start {i + 1}: exit {rc}, {s:.0f} s: {' '.join(last)}")
    if killed_at:
        print(f"node 2 killed at {killed_at[0]} of {n} runs ({killed_at[1]:.0f} s); "
              f"{alive} node(s) active at the end")
    records = sorted(p.stem for p in (out / "results.d").glob("*.json"))
    ok = records == sorted(r.run_id for r in study.runs)
    print(f"{len(records)} records for {n} runs, {len(set(records))} distinct: "
          f"{'every run exactly once' if ok else 'MISMATCH'}")
    print(f"{n} runs in {wall:.0f} s on the cluster: {n / wall:.1f} runs/s end to end "
          "(both starts, the table included)")
    table = read_table(out)
    if args.check_every:
        sub = dataclasses.replace(study, runs=study.runs[::args.check_every])
        t3 = time.perf_counter()
        run_study(sub, tmp / "local", workers=2, progress=False)
        local_s = time.perf_counter() - t3
        ref = read_table(tmp / "local")
        cols = [c for c in ref.column_names if c != "wall_s"]
        mine = table.filter(pc.is_in(table["run_id"], value_set=ref["run_id"]))
        same = (cols == [c for c in mine.column_names if c in cols]
                and mine.select(cols).equals(ref.select(cols)))     # bitwise, nulls too
        print(f"{len(ref)} runs (every {args.check_every}th) on the local pool in {local_s:.0f} s "
              f"({len(ref) / local_s:.1f} runs/s): {'equal' if same else 'DIFFERENT'} "
              "value for value")
        ok = ok and same
    return 0 if ok and starts[-1][0] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
