"""The older module names (sim/_moved.py): each imports as the moved module itself."""
from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path

import pytest

import sim
from sim._moved import MOVED

REPO = Path(__file__).parents[3]


@pytest.mark.parametrize("old", sorted(MOVED))
def test_an_old_name_is_the_moved_module_itself(old):
    new = importlib.import_module(MOVED[old])
    assert importlib.import_module(old) is new
    assert sys.modules[old] is new
    assert new.__spec__.name == MOVED[old]          # the module's own spec, not the alias's
    parent, _, leaf = old.rpartition(".")
    assert getattr(importlib.import_module(parent), leaf) is new   # from sim.eval import kitti
    # no file left at the old name: the table entry is what makes it importable
    assert not (REPO / Path(*old.split("."))).with_suffix(".py").exists()


def test_names_from_old_modules_are_the_same_objects():
    from sim.base.errors import UserError
    from sim.errors import UserError as OldUserError
    from sim.run.runner import run_scenario
    from sim.runner import run_scenario as old_run

    assert OldUserError is UserError and old_run is run_scenario
    assert sim.errors.UserError is UserError          # the attribute of the package, too


def test_an_unknown_name_under_sim_is_still_an_error():
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("sim.no_such_module")


def test_python_m_of_the_old_rows_name_still_runs():
    out = subprocess.run([sys.executable, "-m", "sim.eval.rows", "--help"], cwd=REPO,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "ours reference" in out.stdout          # the usage line of sim.kitti.rows
    assert out.stdout == subprocess.run([sys.executable, "-m", "sim.kitti.rows", "--help"],
                                        cwd=REPO, capture_output=True, text=True,
                                        timeout=120).stdout


def test_names_of_the_old_experiment_modules_are_the_experiments_own():
    from sim.eval.peers import ranking
    from sim.eval.range_dt import dt_changes
    from sim.eval.sim_to_real import _has, replay_folder
    from sim.experiments import peers, range_dt, sim_to_real

    assert replay_folder is sim_to_real.replay_folder and _has is sim_to_real._has
    assert ranking is peers.ranking and dt_changes is range_dt.dt_changes


def test_no_library_module_imports_an_old_name():
    import ast

    old = set(MOVED) | {"sim.eval." + p.stem for p in (REPO / "sim" / "eval").glob("*.py")}
    found = []
    for root in ("sim", "robmot", "benchmarks"):
        for path in sorted((REPO / root).rglob("*.py")):
            if path.parent == REPO / "sim" / "eval" or path.name == "_moved.py":
                continue
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                    [node.module or ""] if isinstance(node, ast.ImportFrom) else []
                found += [f"{path.relative_to(REPO)}: {n}" for n in names
                          if n in old or n == "sim.eval"]
    assert not found, found
