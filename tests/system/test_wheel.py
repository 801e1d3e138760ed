"""The wheel stands alone (issue 28): built from the checkout's files, installed with its
extras into a fresh venv, and its `robmot` run from an empty folder; the named scenario,
study and profiles and the vendored KITTI data come from the installed package (package
data, sim.base.paths), nothing is written into the install, and the truth cache goes to the
user's cache folder.

The slow test needs the package registry (pip installs the wheel's dependencies, pinned by
constraints.txt) and a few minutes (numba compiles the kernels in the fresh venv once).
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _packages_on_disk() -> list[str]:
    return sorted(".".join(p.parent.relative_to(REPO).parts)
                  for top in ("robmot", "sim") for p in (REPO / top).rglob("__init__.py"))


def test_the_wheel_lists_every_package():
    """pyproject.toml names the wheel's packages one by one (it maps scenarios/ and data/
    into it, which `packages.find` cannot): a new package folder must be added there."""
    cfg = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = [p for p in cfg["packages"] if not p.startswith("sim._shipped")]
    missing = sorted(set(_packages_on_disk()) - set(listed))
    assert not missing, f"pyproject.toml [tool.setuptools] packages: add {missing}"
    assert sorted(listed) == _packages_on_disk()
    assert cfg["package-dir"] == {"sim._shipped.scenarios": "scenarios",
                                  "sim._shipped.data": "data"}


CLI = "import sys; from sim.cli import main; sys.exit(main())"
PROBE = ("import json; from sim.base import paths; from sim.io import vendored; "
         "print(json.dumps({'installed': paths.INSTALLED, 'root': str(paths.REPO_ROOT), "
         "'kitti': str(vendored.KITTI), 'scenarios': str(paths.SCENARIO_DIR)}))")


def _files(folder: Path, skip=("__pycache__",)) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and not set(p.relative_to(folder).parts) & set(skip)}


@pytest.fixture(scope="module")
def wheel_env(tmp_path_factory):
    """(venv bin folder, environment, scratch folder): the wheel built from the checkout's
    files (tracked and untracked-not-ignored: what a commit of this tree would hold),
    installed with [all] under constraints.txt into a fresh venv."""
    if shutil.which("git") is None or not (REPO / ".git").exists():
        pytest.skip("needs a git checkout (the wheel is built from its files)")
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    names = subprocess.run(["git", "ls-files", "-z", "--cached", "--others",
                            "--exclude-standard"], cwd=REPO, check=True,
                           capture_output=True).stdout.decode().split("\0")
    for name in filter(None, names):
        if (REPO / name).is_file():           # a file deleted but not yet staged is skipped
            (src / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / name, src / name)
    # "./…": a bare folder name would be looked up on the package index
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w",
                    str(tmp / "dist"), f"{src}{os.sep}"], check=True)
    wheel = next((tmp / "dist").glob("robmot_testbed-*.whl"))
    subprocess.run([sys.executable, "-m", "venv", str(tmp / "venv")], check=True)
    bin_ = tmp / "venv" / "bin"
    subprocess.run([str(bin_ / "pip"), "install", "-q", "-c", str(REPO / "constraints.txt"),
                    f"{wheel}[all]"], check=True)
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "ROBMOT_CACHE", "XDG_CACHE_HOME", "VIRTUAL_ENV")}
    env |= {"PATH": f"{bin_}{os.pathsep}{env.get('PATH', '')}", "HOME": str(tmp / "home"),
            "XDG_CACHE_HOME": str(tmp / "xdg")}
    (tmp / "home").mkdir()
    return bin_, env, tmp


def _ok(cmd, *, cwd, env) -> subprocess.CompletedProcess:
    r = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True)
    assert r.returncode == 0, f"{cmd}: exit {r.returncode}\n{r.stderr[-3000:]}"
    return r


@pytest.mark.slow
@pytest.mark.timeout(3600)
def test_the_installed_wheel_runs_from_an_empty_folder(wheel_env):
    bin_, env, tmp = wheel_env
    site = next((tmp / "venv" / "lib").glob("python3.*/site-packages"))
    work = tmp / "empty"
    work.mkdir()
    probe = json.loads(_ok([bin_ / "python", "-c", PROBE], cwd=work, env=env).stdout)
    shipped = site / "sim" / "_shipped"
    assert probe == {"installed": True, "root": str(shipped), "kitti": str(shipped / "data/kitti"),
                     "scenarios": str(shipped / "scenarios")}
    before = _files(site)

    # the checkout runs the same commands: the installed package must give the same files
    here = tmp / "checkout"
    here.mkdir()
    cenv = {**os.environ, "PYTHONPATH": str(REPO), "ROBMOT_CACHE": str(tmp / "checkout-cache")}
    checkout = [sys.executable, "-c", CLI]
    kitti = REPO / "data" / "kitti"
    rb = bin_ / "robmot"
    shipped_kitti = shipped / "data" / "kitti"

    # a named scenario (package data); its truth goes to the user's cache folder
    _ok([rb, "run", "parked_drift", "--seed", "0", "--set", "duration=3", "--out", "r", "--quiet"],
        cwd=work, env=env)
    _ok([*checkout, "run", "parked_drift", "--seed", "0", "--set", "duration=3", "--out", "r",
         "--quiet"], cwd=here, env=cenv)
    assert _files(work / "r") == _files(here / "r")
    assert json.loads((work / "r" / "metrics.json").read_text())["summary"]["TP"] > 0
    assert len(list((tmp / "xdg" / "robmot" / "truth").glob("scripted-*.npz"))) == 1

    # a named study (package data), with its report
    _ok([rb, "study", "smoke", "--out", "s", "--quiet"], cwd=work, env=env)
    import pyarrow.parquet as pq

    table = pq.read_table(work / "s" / "results.parquet").to_pylist()
    assert len(table) == 8 and {r["tracker"] for r in table} == {"robmot", "robmot-no-dt"}
    assert all(0 < r["HOTA"] <= 100 for r in table)             # percent (robmot.units)
    assert any(r["HOTA"] > 1 for r in table)
    assert (work / "s" / "report.md").is_file()

    # the vendored KITTI data from the install: track, then eval on the shipped labels
    _ok([rb, "track", shipped_kitti / "detections" / "casa", "t", "--preset", "casa", "--calib",
         shipped_kitti / "calib"], cwd=work, env=env)
    _ok([*checkout, "track", kitti / "detections" / "casa", "t", "--preset", "casa", "--calib",
         kitti / "calib"], cwd=here, env=cenv)
    assert _files(work / "t") == _files(here / "t")
    got = json.loads(_ok([rb, "eval", "t", "--json"], cwd=work, env=env).stdout)
    want = json.loads(_ok([*checkout, "eval", "t", "--json"], cwd=here, env=cenv).stdout)
    assert got["labels"] == str(shipped_kitti / "label_02")
    assert 0.5 < got["combined"]["HOTA"] and got["combined"] == want["combined"]

    # nothing written into the install (numba's compiled kernels aside: __pycache__, as .pyc)
    assert _files(site) == before
