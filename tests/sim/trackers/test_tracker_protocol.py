"""The tracker protocol (docs/trackers.md): the documented example run through every command,
settings as keyword arguments, one-line errors, checked Tracks."""
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from sim.base.errors import UserError
from sim.base.paths import REPO_ROOT
from sim.cli import main
from sim.pytest_plugin import testbed  # noqa: F401 (the fixture)
from sim.run.runner import run_scenario
from sim.run.scenario import load_scenario

DOC = REPO_ROOT / "docs" / "trackers.md"
SPEC = "mytrack.cvkf:make_tracker"


def _example_code() -> str:
    """The first ```python block after 'A complete example' in docs/trackers.md."""
    text = DOC.read_text(encoding="utf-8")
    part = text[text.index("## A complete example"):]
    return re.search(r"```python\n(.*?)```", part, re.S).group(1)


@pytest.fixture
def plugin_dir(tmp_path, monkeypatch):
    """The documented example saved as mytrack/cvkf.py on the path (and for subprocesses)."""
    pkg = tmp_path / "plug" / "mytrack"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "cvkf.py").write_text(_example_code())
    monkeypatch.syspath_prepend(str(pkg.parent))
    yield pkg.parent
    for m in [m for m in sys.modules if m == "mytrack" or m.startswith("mytrack.")]:
        del sys.modules[m]
    from sim.trackers import _unregister

    for name in (SPEC, "mytrack.cvkf:CVKF", "mytrack.bad:make", "mytrack.shape:make",
                 "mytrack.boom:make"):
        _unregister(name)


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_the_documented_example_runs_with_its_own_settings(plugin_dir, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "prolonged_occlusion", "--seed", "0", "--out", str(out), "--quiet",
                 "--tracker", SPEC, "--tracker-set", "max_age=5", "--set", "duration=6"]) == 0
    import yaml

    cfg = yaml.safe_load((out / "config.yaml").read_text())
    assert cfg["run"]["tracker"] == SPEC and cfg["run"]["tracker_settings"] == {"max_age": 5}
    assert cfg["scenario"]["tracker"]["set"] == {"max_age": 5}
    assert cfg["scenario"]["tracker"]["config"] is None       # no RobMOT config claimed
    line = capsys.readouterr().err
    assert f"[{SPEC}]" in line
    # the setting reaches the factory: max_age changes what the tracker does
    s = load_scenario("prolonged_occlusion", ["seed=0", "duration=6"])
    a = run_scenario(s, tracker=SPEC, tracker_set={"max_age": 1}).metrics["summary"]
    b = run_scenario(s, tracker=SPEC, tracker_set={"max_age": 20}).metrics["summary"]
    assert a["drift_coverage"] < b["drift_coverage"]
    # the same numbers as the scenario's own tracker.set and as a factory object
    from mytrack.cvkf import make_tracker

    c = run_scenario(load_scenario("prolonged_occlusion", [
        "seed=0", "duration=6", f"tracker.name={SPEC}", "tracker.set.max_age=20"]))
    d = run_scenario(s, tracker=make_tracker, tracker_set={"max_age": 20})
    assert c.metrics["summary"] == b == d.metrics["summary"]


def test_the_example_on_real_kitti_with_robmot_track(plugin_dir, tmp_path, capsys):
    det = tmp_path / "det"
    det.mkdir()
    src = REPO_ROOT / "data/kitti/detections/pvrcnn"
    f = next(iter(sorted(src.glob("0001.txt*"))))
    (det / f.name).write_bytes(f.read_bytes())
    out = tmp_path / "trk"
    assert main(["track", str(det), str(out), "--tracker", SPEC, "--tracker-set",
                 "min_score=0.5", "--calib", str(REPO_ROOT / "data/kitti/calib"),
                 "--eval", "0001"]) == 0
    text = capsys.readouterr().out
    rows = (out / "0001.txt").read_text().splitlines()
    assert len(rows) > 500 and all(len(r.split()) == 18 for r in rows)
    hota = float(re.search(r"combined\s+([\d.]+)", text).group(1))
    assert hota > 50.0                      # a working tracker on real detections
    # RobMOT's own options are refused for another tracker, naming the flag
    assert main(["track", str(det), str(tmp_path / "x"), "--tracker", SPEC,
                 "--preset", "casa"]) == 2
    assert "--preset: a RobMOT option" in _one_error_line(capsys)
    assert main(["track", str(det), str(tmp_path / "x"), "--tracker", SPEC,
                 "--tracker-set", "nope=1"]) == 2
    assert "--tracker-set nope: expected a setting of tracker" in _one_error_line(capsys)
    assert not (tmp_path / "x").exists()


def test_the_example_in_a_study_sweeping_its_setting(plugin_dir, tmp_path):
    from sim.study import run_study, study_from_dict
    from sim.study.table import read_table

    study = study_from_dict({"name": "sweep", "scenarios": ["prolonged_occlusion"],
                             "trackers": [SPEC], "seeds": [0],
                             "grid": {"tracker.set.max_age": [1, 20]},
                             "set": {"duration": 6.0}})
    assert len(study.runs) == 2
    out = run_study(study, tmp_path / "st", workers=1, progress=False)
    assert (out.ran, out.failed) == (2, 0)
    tab = read_table(tmp_path / "st")
    cov = dict(
        zip(
            tab["tracker.set.max_age"].to_pylist(), tab["drift_coverage"].to_pylist(), strict=False
        )
    )
    assert cov[1] < cov[20]
    # a setting the tracker does not take: one error naming the study field
    from sim.base.errors import ConfigError

    with pytest.raises(ConfigError, match=r"tracker\.set\.nope.*a setting of tracker"):
        study_from_dict({"name": "bad", "scenarios": ["prolonged_occlusion"],
                         "trackers": [SPEC], "seeds": [0], "set": {"tracker.set.nope": 1}})


def test_the_example_in_regress_view_and_the_pytest_plugin(plugin_dir, tmp_path, testbed):  # noqa: F811  (the imported fixture)
    from sim.regress import regress

    rep = regress(SPEC, cases=("ghost_storm",), tracker_set={"max_age": 5})
    assert rep.result.tracker == SPEC and len(rep.checks) > 0
    s = testbed.run("ghost_storm", tracker=SPEC, tracker_set={"max_age": 5}, duration=4)
    from sim.metrics.units import for_output  # the plugin's summary: percent, as the file

    assert s == for_output(run_scenario(load_scenario("ghost_storm", ["duration=4"]), tracker=SPEC,
                                        tracker_set={"max_age": 5}).metrics)["summary"]
    run = tmp_path / "r"
    assert main(["run", "ghost_storm", "--seed", "0", "--out", str(run), "--quiet",
                 "--tracker", SPEC, "--tracker-set", "max_age=5", "--set", "duration=3"]) == 0
    rrd = tmp_path / "r.rrd"
    assert main(["view", str(run), "--out", str(rrd)]) == 0
    assert rrd.stat().st_size > 1000
    # view re-tracks the run with another tracker on request
    assert main(["view", str(run), "--out", str(tmp_path / "r2.rrd"), "--tracker", "robmot"]) == 0


def _write(pkg: Path, name: str, body: str) -> None:
    (pkg / "mytrack" / f"{name}.py").write_text(body)


def test_one_line_errors_say_what_failed(plugin_dir, tmp_path, capsys):
    def run(tracker, *extra):
        rc = main(["run", "ghost_storm", "--seed", "0", "--out", str(tmp_path / "o"), "--quiet",
                   "--set", "duration=1", "--tracker", tracker, *extra])
        assert rc == 2 and not (tmp_path / "o").exists()
        return _one_error_line(capsys)

    assert "module 'nosuchpkg.x' not found on the Python path" in run("nosuchpkg.x:f")
    _write(plugin_dir, "bad", "import not_a_module_anywhere\n")
    msg = run("mytrack.bad:make")
    assert "importing module 'mytrack.bad' failed: ModuleNotFoundError" in msg
    assert "not_a_module_anywhere" in msg and "bad.py:1" in msg
    msg = run("mytrack.cvkf:make_trackr")
    assert "has no 'make_trackr'" in msg and "make_tracker" in msg
    _write(plugin_dir, "boom", "def make(rate=1.0):\n    raise ValueError('rate must be < 1')\n")
    msg = run("mytrack.boom:make")
    assert "make(rate=" not in msg and "make() raised ValueError: rate must be < 1" in msg
    _write(plugin_dir, "shape", """
import numpy as np
from robmot.types import Tracks

class T:
    def step(self, frame, ego_pose=None):
        n = 2
        return Tracks(ids=np.arange(n), xyz=np.zeros((n, 2)), xyz_pred=np.zeros((n, 3)),
                      lwh=np.ones((n, 3)), yaw=np.zeros(n), velocity=np.zeros((n, 2)),
                      P_diag=np.zeros((n, 6)), confirmed=np.ones(n, bool),
                      certainty=np.zeros(n), matched=np.ones(n, bool),
                      det_index=np.full(n, -1), score=np.zeros(n), reported=np.ones(n, bool))

def make():
    return T()
""")
    msg = run("mytrack.shape:make")
    assert "frame 0: step() returned Tracks.xyz of shape (2, 2), expected (T, 3)" in msg
    assert "--tracker-set max_agex: expected a setting of tracker" in run(SPEC, "--tracker-set",
                                                                          "max_agex=1")
    assert "--tracker-set 'max_age': expected KEY=VALUE" in run(SPEC, "--tracker-set", "max_age")


def test_checked_tracks_and_what_a_tracker_provides():
    from robmot.types import Tracks
    from sim.trackers import Checked, make_tracks
    from sim.trackers.protocol import OPTIONAL, check_tracks

    t = make_tracks([3, 4], np.zeros((2, 3)), np.ones((2, 3)), np.zeros(2), frame=7,
                    det_index=[0, -1])
    assert isinstance(t, Tracks) and t.frame == 7
    assert t.matched.tolist() == [True, False] and t.reported.all() and t.confirmed.all()
    check_tracks(t, "x", 0, n_detections=1)
    with pytest.raises(UserError, match=r"det_index 1, but the frame has 1 detections"):
        check_tracks(make_tracks([1], np.zeros((1, 3)), np.ones((1, 3)), [0.0], det_index=[1]),
                     "x", 0, n_detections=1)
    with pytest.raises(UserError, match="track id 5 more than once"):
        check_tracks(make_tracks([5, 5], np.zeros((2, 3)), np.ones((2, 3)), np.zeros(2)), "x", 0)
    with pytest.raises(UserError, match="returned list, expected a robmot.Tracks"):
        check_tracks([], "x", 0)

    class Frame:
        detections = type("D", (), {"__len__": lambda self: 1})()

    class Partial:          # gives det_index on every frame, xyz_pred only on the first
        n = 0

        def step(self, frame, ego_pose=None):
            self.n += 1
            extra = {"xyz_pred": np.zeros((1, 3))} if self.n == 1 else {}
            return make_tracks([1], np.zeros((1, 3)), np.ones((1, 3)), [0.0], det_index=[0],
                               **extra)

    c = Checked("p", Partial())
    assert c.provides == frozenset(OPTIONAL)                # nothing seen yet
    c.step(Frame())
    c.step(Frame())
    assert c.provides == {"det_index", "matched", "reported"}   # given on every frame
    assert c.finalize([1, 2]) == [1, 2]                      # finalize is optional

    class Declares(Partial):
        provides = ("det_index",)

    assert Checked("d", Declares()).provides == {"det_index"}

    class Wrong(Partial):
        provides = ("colour",)

    with pytest.raises(UserError, match="'colour', which is no optional Tracks field"):
        Checked("w", Wrong())


def test_builtins_keep_robmots_settings_and_plugins_get_none_of_them():
    from sim.trackers import entry, uses_robmot_config

    for name in ("robmot", "robmot-no-dt", "robmot-code", "nearest", "oracle"):
        assert uses_robmot_config(name)
    assert not uses_robmot_config("sim.trackers.nearest:make_tracker")
    seen = {}

    def factory(max_age=2, dt=None):
        seen.update(max_age=max_age, dt=dt)
        return entry("sim.trackers.nearest:make_tracker").factory(max_misses=max_age, dt=dt)

    s = load_scenario("ghost_storm", ["duration=1"])
    run_scenario(s, tracker=factory, tracker_set={"max_age": 4})
    assert seen == {"max_age": 4, "dt": s.dt}                # settings + the dt context only
    with pytest.raises(UserError, match="takes RobMOT's settings"):
        run_scenario(s, tracker="robmot", tracker_set={"sigma": 2.0})


def test_robmot_tune_searches_a_plugins_own_settings(plugin_dir, tmp_path, capsys):
    import yaml

    out = tmp_path / "tuned.yaml"
    assert main(["tune", "--tracker", SPEC, "--detections",
                 str(REPO_ROOT / "data/kitti/detections/pvrcnn"), "--split", "0001",
                 "--fields", "max_age,min_score", "--tracker-set", "min_hits=2",
                 "--budget", "3", "--workers", "1", "--quiet", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    doc = yaml.safe_load(out.read_text())
    assert doc["tracker"] == SPEC and doc["set"]["min_hits"] == 2
    assert set(doc["set"]) == {"min_hits", "max_age", "min_score"}
    assert 0 <= doc["set"]["max_age"] <= 20 and isinstance(doc["set"]["max_age"], int)
    assert doc["tuned"]["trials"] == 3 and 30 < doc["tuned"]["value"] <= 100
    assert f"use: --tracker {SPEC} --tracker-set min_hits=2" in text
    # the written settings reproduce the tuned value through robmot track --eval
    trk = tmp_path / "trk"
    det = tmp_path / "det"
    det.mkdir()
    f = next(iter(sorted((REPO_ROOT / "data/kitti/detections/pvrcnn").glob("0001.txt*"))))
    (det / f.name).write_bytes(f.read_bytes())
    flags = [a for k, v in doc["set"].items() for a in ("--tracker-set", f"{k}={v}")]
    assert main(["track", str(det), str(trk), "--tracker", SPEC, *flags, "--eval", "0001"]) == 0
    hota = float(re.search(r"combined\s+([\d.]+)", capsys.readouterr().out).group(1))
    assert abs(hota - doc["tuned"]["value"]) < 0.01          # both in percent
    # RobMOT's options are refused for another tracker; a setting with no range is named
    assert main(["tune", "--tracker", SPEC, "--detections", str(det), "--preset", "casa",
                 "--out", str(tmp_path / "x.yaml")]) == 2
    assert "--preset: a RobMOT option" in _one_error_line(capsys)
    assert main(["tune", "--tracker", SPEC, "--detections", str(det), "--fields", "dt",
                 "--out", str(tmp_path / "x.yaml")]) == 2
    assert "no range for setting 'dt'" in _one_error_line(capsys)


def test_robmot_track_gives_kitti_rows_and_writes_a_trackers_own_2d_boxes(tmp_path):
    """frame.kitti holds the rows as read; a tracker's make_tracks(bbox2d=) is what is written."""
    from sim.cli.track import step_boxes
    from sim.io.kitti import load_sequence
    from sim.trackers import make_tracks

    f = next(iter(sorted((REPO_ROOT / "data/kitti/detections/pvrcnn").glob("0001.txt*"))))
    seq, boxes, calib = load_sequence(f, REPO_ROOT / "data/kitti/calib", None)
    seen = []

    class EachBox:        # every detection its own track, carrying its 2D box shifted by 1 px
        def step(self, frame, ego_pose=None):
            k = frame.kitti
            seen.append(frame.calib is not None and len(k["score"]) == len(frame.detections))
            n = len(frame.detections)
            return make_tracks(np.arange(n) + 1000 * frame.frame, frame.detections.xyz,
                               frame.detections.lwh, frame.detections.yaw, frame=frame.frame,
                               det_index=np.arange(n), bbox2d=k["bbox2d"] + 1.0)

    rows, bbox2d = step_boxes(boxes, seq.n_frames, EachBox, seq, calib)
    assert all(seen) and len(rows) == len(seq)
    np.testing.assert_array_equal(bbox2d, boxes.bbox2d[rows.det_index] + 1.0)


def test_robmot_bench_times_any_tracker(plugin_dir, capsys):
    assert main(["bench", "--tracker", SPEC, "--tracker-set", "min_score=0.5", "--detections",
                 str(REPO_ROOT / "data/kitti/detections/pvrcnn"), "--split", "0001",
                 "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    m = re.search(r"step ([\d,]+) frames/s .* in process ([\d,]+) frames/s", out)
    assert m and "--preset pvrcnn" in out and "1 sequences, 447 frames" in out
    assert int(m.group(1).replace(",", "")) > 0 and int(m.group(2).replace(",", "")) > 0
    assert main(["bench", "--tracker-set", "a=1"]) == 2


def test_regress_baseline_of_a_plugin_keeps_its_settings(plugin_dir, tmp_path, capsys):
    import json

    import yaml

    suite = tmp_path / "suite.yaml"
    suite.write_text(yaml.safe_dump({
        "name": "tiny", "seeds": [0, 1],
        "cases": [{"name": "ghosts", "scenario": "ghost_storm", "duration": 3.0}],
        "metrics": {"HOTA": {"floor_abs": 0.01}, "drift_coverage": {"floor_abs": 0.02}}}))
    base = tmp_path / "b.json"
    args = ["regress", "--suite", str(suite), "--baseline", str(base), "--tracker", SPEC]
    assert main([*args, "--tracker-set", "max_age=5", "--update"]) == 0
    data = json.loads(base.read_text())
    assert data["tracker"] == SPEC and data["tracker_settings"] == {"max_age": 5}
    capsys.readouterr()
    assert main([*args, "--tracker-set", "max_age=5"]) == 0           # itself: 0 regressed
    cap = capsys.readouterr()
    assert "0 regressed" in cap.out and "note:" not in cap.err
    main([*args, "--tracker-set", "max_age=0"])                         # other settings: said
    assert "note: baseline made with --tracker-set {'max_age': 5}" in capsys.readouterr().err


def test_a_study_report_says_why_a_plugins_metric_is_not_available(plugin_dir, tmp_path):
    """A plugin that gives no det_index: its stress metrics are null in the results table, and
    the report names them with metrics.json's reason."""
    from sim.report import write_report
    from sim.study import run_study, study_from_dict
    from sim.study.table import read_table, unavailable_reasons

    _write(plugin_dir, "boxonly", """
from sim.trackers import make_tracks
from mytrack.cvkf import CVKF

class BoxOnly(CVKF):            # the example's tracks, without det_index / matched / xyz_pred
    provides = None             # what make_tracks is given, not the example's declaration

    def step(self, frame, ego_pose=None):
        t = super().step(frame, ego_pose)
        return make_tracks(t.ids, t.xyz, t.lwh, t.yaw, frame=t.frame, reported=t.reported,
                           confirmed=t.confirmed)

def make(dt=0.1):
    return BoxOnly(dt=dt)
""")
    study = study_from_dict({"name": "why", "scenarios": ["ghost_storm"], "seeds": [0, 1],
                             "trackers": ["robmot", "mytrack.boxonly:make"],
                             "set": {"duration": 3.0}})
    out = run_study(study, tmp_path / "st", workers=1, progress=False)
    assert (out.ran, out.failed) == (4, 0)
    table = read_table(tmp_path / "st")
    why = unavailable_reasons(table)
    assert set(why) == {"mytrack.boxonly:make"}
    assert "det_index" in why["mytrack.boxonly:make"]["drift_mean_m"]
    rows = {(r["tracker"], r["seed"]): r for r in table.to_pylist()}
    assert rows[("mytrack.boxonly:make", 0)]["ghost_tracks_confirmed"] is None
    assert rows[("robmot", 0)]["ghost_tracks_confirmed"] is not None
    assert rows[("mytrack.boxonly:make", 0)]["HOTA"] > 0          # what it does give is there
    text = write_report(tmp_path / "st").read_text()
    line = next(ln for ln in text.splitlines() if ln.startswith("- `mytrack.boxonly:make`:"))
    assert "drift mean [m]" in line and "needs det_index" in line
