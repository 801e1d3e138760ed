"""A study on a real Ray cluster: two nodes started with `ray start --head` / `ray start
--address` on this machine (sim.study.local_cluster), `robmot study --executor ray --address`,
the second node killed mid-study; the study finishes (Ray resubmits the lost chunks on the
node that remains, or a restart of the same command resumes) with every run exactly once and
the same table as the local pool."""
from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from sim.study import load_study, read_table, run_study

pytestmark = pytest.mark.slow

REPO = Path(__file__).parents[3]
STUDY = {"name": "cluster_kill", "scenarios": ["prolonged_occlusion", "ghost_storm"],
         "trackers": ["robmot", "robmot-no-dt"], "seeds": {"count": 4, "start": 0},
         "grid": {"noise.sigma_scale": [1.0, 2.0]}, "set": {"duration": 2.0}}   # 32 runs


@pytest.fixture(autouse=True)
def _own_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("ROBMOT_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def _study_cmd(path: Path, out: Path, address: str) -> list[str]:
    return [sys.executable, "-c", "import sys; from sim.cli import main; sys.exit(main())",
            "study", str(path), "--out", str(out), "--executor", "ray", "--address", address,
            "--no-report", "--quiet"]


def test_two_node_cluster_survives_a_killed_node_with_the_local_pool_s_table(tmp_path):
    pytest.importorskip("ray")
    from sim.study.local_cluster import LocalCluster

    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(STUDY, sort_keys=False))
    study = load_study(path)
    n = len(study.runs)
    cache = {"ROBMOT_CACHE": os.environ["ROBMOT_CACHE"]}      # the nodes' workers: ours too
    local = run_study(study, tmp_path / "local", workers=2, progress=False)
    assert (local.ran, local.failed) == (n, 0)

    out = tmp_path / "ray"
    with LocalCluster(nodes=2, env=cache) as cluster:
        cluster.wait_for_nodes(2)
        env = cluster.env
        proc = subprocess.Popen(_study_cmd(path, out, cluster.address), cwd=REPO, env=env,
                                stderr=subprocess.PIPE, text=True)
        end = time.monotonic() + 600
        while len(list((out / "results.d").glob("*.json"))) < 4 and proc.poll() is None:
            assert time.monotonic() < end, "no 4 records in 600 s"
            time.sleep(0.5)
        killed_at = len(list((out / "results.d").glob("*.json")))
        assert proc.poll() is None, "the study ended before the node was killed"
        assert killed_at < n
        assert cluster.kill_node(1)
        _, err = proc.communicate(timeout=900)
        if proc.returncode == 1:       # lost chunks reported as failed: restart resumes them
            again = subprocess.run(_study_cmd(path, out, cluster.address), cwd=REPO, env=env,
                                   stderr=subprocess.PIPE, text=True, timeout=900)
            assert again.returncode == 0, again.stderr[-3000:]
        else:
            assert proc.returncode == 0, err[-3000:]
        cluster.wait_for_nodes(1, timeout=180)

    records = sorted(p.stem for p in (out / "results.d").glob("*.json"))
    assert records == sorted(r.run_id for r in study.runs)      # each run once, none lost
    assert not list(out.glob("errors.d/*.txt"))                  # no run left failed
    a, b = read_table(tmp_path / "local"), read_table(out)
    assert a.num_rows == b.num_rows == n
    assert a["run_id"].to_pylist() == b["run_id"].to_pylist()    # expansion order
    # every column but the measured wall_s bitwise equal, schema and metadata too
    assert a.drop(["wall_s"]).equals(b.drop(["wall_s"]), check_metadata=True)
    assert a.schema == b.schema
