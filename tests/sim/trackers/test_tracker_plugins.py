"""Your own tracker in the testbed: by registry name or as 'package.module:factory'."""

from sim.cli import main
from sim.run.runner import run_scenario
from sim.run.scenario import load_scenario
from sim.study import study_from_dict
from sim.trackers import TRACKERS, is_known

SPEC = "sim.trackers.nearest:make_tracker"


def test_module_factory_spec_is_imported_and_registered():
    from sim.trackers import _unregister

    _unregister(SPEC)
    assert is_known(SPEC) and SPEC in TRACKERS
    assert not is_known("sim.trackers.nearest:no_such_factory")
    assert not is_known("no_such_package.mod:f")
    assert not is_known("nearest_without_colon")


def test_robmot_run_with_a_module_factory_tracker(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["run", "ghost_storm", "--seed", "0", "--out", str(out), "--tracker", SPEC,
               "--set", "duration=5"])
    assert rc == 0 and (out / "tracks" / "0000.txt").stat().st_size > 0
    cap = capsys.readouterr()
    assert SPEC in cap.out + cap.err


def test_unknown_module_factory_is_a_one_line_error(tmp_path, capsys):
    rc = main(["run", "ghost_storm", "--seed", "0", "--out", str(tmp_path / "x"),
               "--tracker", "no_such_package.mod:f"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "--tracker no_such_package.mod:f" in err[0]
    assert "module 'no_such_package.mod' not found on the Python path" in err[0]
    assert not (tmp_path / "x").exists()


def test_study_accepts_module_factory_trackers():
    study = study_from_dict({"name": "p", "scenarios": ["ghost_storm"],
                             "trackers": ["robmot", SPEC], "seeds": [0], "set": {"duration": 2.0}})
    assert [r.tracker for r in study.runs] == ["robmot", SPEC]


def test_naive_floor_below_robmot_on_ghosts():
    sc = load_scenario("ghost_storm", ["duration=10"])
    naive = run_scenario(sc, tracker="nearest").metrics["summary"]
    robmot = run_scenario(sc, tracker="robmot").metrics["summary"]
    assert naive["ghost_tracks_confirmed"] > robmot["ghost_tracks_confirmed"]
    assert naive["MOTA"] < robmot["MOTA"]
