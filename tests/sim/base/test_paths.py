"""sim.base.paths: where the shipped files are found and where the cache goes (issue 28.2:
nothing is written into the install or into a checkout the user did not run in)."""
from __future__ import annotations

from pathlib import Path

import pytest

from sim.base import paths
from sim.cli import build_parser, main

REPO = Path(__file__).resolve().parents[3]


def test_in_a_checkout_the_shipped_files_are_its_folders():
    assert not paths.INSTALLED and paths.CHECKOUT == REPO == paths.REPO_ROOT
    assert (paths.SCENARIO_DIR / "parked_drift.yaml").is_file()
    assert (paths.STUDY_DIR / "smoke.yaml").is_file()
    assert (paths.REGRESS_DIR / "suite.yaml").is_file()
    assert (paths.PROFILE_DIR / "casa.yaml").is_file()
    assert (paths.KITTI_DIR / "label_02" / "0000.txt.gz").is_file()


@pytest.mark.parametrize("env, want", [
    ({"ROBMOT_CACHE": "/c/robmot-here", "XDG_CACHE_HOME": "/x"}, "/c/robmot-here"),
    ({"XDG_CACHE_HOME": "/x/cache"}, "/x/cache/robmot"),
    ({"XDG_CACHE_HOME": "relative/cache"}, "/home/u/.cache/robmot"),   # XDG: absolute only
    ({"XDG_CACHE_HOME": ""}, "/home/u/.cache/robmot"),
    ({}, "/home/u/.cache/robmot"),
])
def test_cache_root_follows_robmot_cache_then_the_xdg_rules(monkeypatch, env, want):
    for k in ("ROBMOT_CACHE", "XDG_CACHE_HOME"):
        monkeypatch.delenv(k, raising=False)
    monkeypatch.setenv("HOME", "/home/u")
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    assert paths.cache_root() == Path(want)


def _tree(folder: Path) -> dict[str, int]:
    return {str(p.relative_to(folder)): p.stat().st_mtime_ns
            for p in folder.rglob("*") if p.is_file()} if folder.is_dir() else {}


def test_a_run_from_elsewhere_caches_its_truth_in_the_users_cache(tmp_path, monkeypatch):
    monkeypatch.delenv("ROBMOT_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.chdir(tmp_path)
    before = _tree(REPO / ".cache")
    assert main(["run", "parked_drift", "--seed", "5", "--set", "duration=1", "--out", "r",
                 "--quiet"]) == 0
    cached = sorted((tmp_path / "xdg" / "robmot" / "truth").glob("scripted-*.npz"))
    assert len(cached) == 1
    assert _tree(REPO / ".cache") == before          # the checkout's old .cache/ untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r", "xdg"]


def test_the_caching_commands_say_where_the_cache_is(capsys):
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices
    for name in ("run", "study", "regress", "view", "tune", "sim-to-real", "reproduce"):
        text = sub[name].format_help()
        assert "$ROBMOT_CACHE" in text and "~/.cache/robmot" in text, name
    assert "~/.cache/robmot" not in sub["eval"].format_help()    # eval caches nothing


def test_regress_update_refuses_to_write_into_an_installed_package(monkeypatch, capsys):
    monkeypatch.setattr(paths, "INSTALLED", True)
    baseline = paths.REGRESS_DIR / "baseline-robmot.json"
    before = baseline.read_bytes()
    assert main(["regress", "--update"]) == 2
    err = capsys.readouterr().err
    assert "--baseline FILE" in err and "installed package" in err and len(err.splitlines()) == 1
    assert baseline.read_bytes() == before
