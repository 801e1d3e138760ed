"""`robmot tune`: the search space, a tiny real search (at least as good as its start, its
preset file reproduces its score), determinism (same seed, same trials), resume after an
interruption (also a real Ctrl-C), a simulated search, and the bad-input paths (one line,
exit 2)."""
from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from robmot.config import preset
from sim.base.errors import UserError
from sim.cli import main
from sim.tune.driver import TuneRequest, tune
from sim.tune.space import FRAC, ScoreStats, build_space

REPO = Path(__file__).parents[3]
KITTI = REPO / "data" / "kitti"
SECOND = KITTI / "detections" / "second"
SPLIT = "0003,0017"          # two short train-minus-val sequences (144 and 145 frames)
STATS = ScoreStats(q005=-2.2, q995=2.9, q99=2.75, n=1000)


def request(tmp_path, name="t.yaml", **kw) -> TuneRequest:
    args = dict(out=tmp_path / name, preset="second", sets={"output": "online"},
                detections=SECOND, calib=KITTI / "calib", split=SPLIT, budget=4, seed=0,
                workers=1, figure=False)
    args.update(kw)
    return TuneRequest(**args)


def trial_values(outcome):
    return [(t.values, round(t.value, 12)) for t in outcome.trials]


# ----------------------------------------------------------------------------------------
# space

def test_space_maps_every_point_to_a_valid_config_and_back():
    base = preset("second", output="online")
    space = build_space(base, None, STATS, fixed={"output": "online"})
    assert space.fields == ("alpha_legit", "alpha_nconf", "alpha_conf", "sigma",
                            "sigma_est_certainty", "score_floor")
    assert FRAC in space.params() and "alpha_nconf" not in space.params()
    for name in space.fields:      # ranges hold the start
        r = space.ranges[name]
        assert r.low <= getattr(base, name) <= r.high
    rng = np.random.default_rng(0)
    for _ in range(200):
        params = {n: (math.exp(rng.uniform(math.log(r.low), math.log(r.high))) if r.log
                      else rng.uniform(r.low, r.high)) for n, r in space.params().items()}
        values = space.values(params)
        cfg = base.replace(**values)                   # raises if α_conf > α_nconf
        assert cfg.alpha_conf <= cfg.alpha_nconf
        assert all(float(f"{v:.4g}") == v for v in values.values())
        # and back: the parameters of these values give the same values
        assert space.values(space.params_of(values)) == pytest.approx(values, rel=1e-3)
    start = {f: getattr(base, f) for f in space.fields}
    assert space.values(space.params_of(start)) == pytest.approx(start)


def test_space_defaults_follow_the_switches():
    code = preset("casa", validity_score="code")
    assert "score_floor" not in build_space(code, None, STATS).fields
    base = preset("casa", use_validity=False)
    assert build_space(base, None, STATS).fields == ("sigma", "baseline_score_threshold",
                                                     "baseline_max_age")
    s = build_space(preset("casa"), ["alpha_conf"], STATS)     # only α_conf: below α_nconf
    assert s.ranges["alpha_conf"].high == preset("casa").alpha_nconf


@pytest.mark.parametrize("names, ranges, fixed, message", [
    ((), None, None, "empty search space"),
    (None, None, {f: 1.0 for f in ("alpha_legit", "alpha_nconf", "alpha_conf", "sigma",
                                   "sigma_est_certainty", "score_floor")}, "empty search space"),
    (["association"], None, None, "not a threshold"),
    (["dt_var_x"], None, None, "not a threshold"),
    (["nope"], None, None, "not a TrackerConfig field"),
    (["baseline_max_age"], None, None, "only used with use_validity=false"),
    (["sigma"], None, {"sigma": 2.0}, "fixed by --set"),
    (["sigma"], {"sigma": (3.0, 1.0)}, None, "LOW < HIGH"),
    (["sigma"], {"alpha_legit": (1.0, 2.0)}, None, "not among the searched"),
])
def test_space_bad_input(names, ranges, fixed, message):
    with pytest.raises(UserError, match=message):
        build_space(preset("casa"), names, STATS, ranges, fixed)


# ----------------------------------------------------------------------------------------
# a tiny real search

def test_tiny_search_is_at_least_as_good_as_its_start_and_its_preset_reproduces_it(tmp_path):
    res = tune(request(tmp_path, budget=5))
    o = res.outcome
    assert len(o.trials) == 5 and o.start is not None and o.start.number == 0
    assert o.start.values == {f: getattr(preset("second"), f) for f in res.space.fields}
    assert o.best.value >= o.start.value
    # the preset file's configuration, tracked and scored, gives the best trial's score
    from sim.cli.track import track_folder
    from sim.kitti.evaluate import evaluate_folder
    from sim.trackers.preset_file import read_preset_file

    pf = read_preset_file(res.preset_file)
    assert pf.preset == "second" and pf.set["output"] == "online"
    assert pf.tuned["value"] == pytest.approx(o.best.value, abs=1e-6)
    assert pf.tuned["units"] == {"rates": "percent"} and 1 < pf.tuned["value"] <= 100
    assert pf.tuned["data"]["split"] == SPLIT and pf.tuned["space"]["sigma"]["high"] == 6
    track_folder(SECOND, tmp_path / "tracks", pf.config, KITTI / "calib",
                 sequences=SPLIT.split(","))
    r = evaluate_folder(tmp_path / "tracks", split=SPLIT, by_range=False)
    # trial values in percent, as every score shown (sim.metrics.units)
    assert 100 * r.combined.summary["HOTA"] == pytest.approx(o.best.value, abs=1e-10)


def test_same_seed_same_trials_other_seed_other_trials(tmp_path):
    a = tune(request(tmp_path, "a.yaml")).outcome
    b = tune(request(tmp_path, "b.yaml")).outcome
    c = tune(request(tmp_path, "c.yaml", seed=1)).outcome
    assert trial_values(a) == trial_values(b)
    assert trial_values(a)[0] == trial_values(c)[0]           # the start
    assert trial_values(a)[1:] != trial_values(c)[1:]


class _Interrupting:
    """A pool that is Ctrl-C'd in its n-th batch."""

    def __init__(self, pool, n):
        self.pool, self.n, self.workers = pool, n, pool.workers

    def evaluate(self, values):
        self.n -= 1
        if self.n == 0:
            raise KeyboardInterrupt
        return self.pool.evaluate(values)

    def close(self, interrupted=False):
        self.pool.close(interrupted)


def test_an_interrupted_search_resumes_with_the_trials_it_would_have_had(tmp_path):
    from sim.tune import search

    whole = tune(request(tmp_path, "whole.yaml", budget=6)).outcome
    real = search.run_search

    def interrupted(spec, make_pool_, db, progress=None):
        return real(spec, lambda: _Interrupting(make_pool_(), 4), db, progress)

    search.run_search = interrupted
    try:
        with pytest.raises(KeyboardInterrupt):
            tune(request(tmp_path, "cut.yaml", budget=6))
    finally:
        search.run_search = real
    import optuna
    from optuna.storages.journal import JournalFileBackend

    storage = optuna.storages.JournalStorage(
        JournalFileBackend(str(tmp_path / "cut.optuna.journal")))
    study = optuna.load_study(study_name=search.STUDY_NAME, storage=storage)
    assert [t.state.name for t in study.trials] == ["COMPLETE"] * 3 + ["FAIL"]
    resumed = tune(request(tmp_path, "cut.yaml", budget=6)).outcome
    assert resumed.resumed == 3 and resumed.ran == 3
    assert trial_values(resumed) == trial_values(whole)
    # a larger budget continues; other settings are refused
    assert tune(request(tmp_path, "cut.yaml", budget=7)).outcome.ran == 1
    with pytest.raises(UserError, match="other settings"):
        tune(request(tmp_path, "cut.yaml", budget=7, seed=3))
    assert not list(tmp_path.glob("*lock"))


def _stored_values(db) -> list:
    import optuna
    from optuna.storages.journal import JournalFileBackend

    from sim.tune import search

    study = optuna.load_study(study_name=search.STUDY_NAME,
                              storage=optuna.storages.JournalStorage(JournalFileBackend(str(db))))
    return study.user_attrs.get("units"), [t.value for t in study.trials]


def test_a_search_stored_in_fractions_resumes_in_them_and_reads_in_percent(tmp_path, monkeypatch):
    """A study made before the objective was stored in percent (no `units` attribute; its
    values and records fractions): read back in percent, resumed in fractions (TPE ranks the
    values), to the trials a search made now has."""
    import optuna

    whole = tune(request(tmp_path, "whole.yaml", budget=6)).outcome
    units, values = _stored_values(tmp_path / "whole.optuna.journal")
    assert units == {"rates": "percent"} and max(values) > 1 and min(values) >= 0
    real = optuna.study.Study.set_user_attr

    def as_before(self, key, value):          # what the code wrote before: no `units`
        if key != "units":
            real(self, key, value)

    monkeypatch.setattr(optuna.study.Study, "set_user_attr", as_before)
    tune(request(tmp_path, "old.yaml", budget=3))
    monkeypatch.undo()
    units, values = _stored_values(tmp_path / "old.optuna.journal")
    assert units is None and max(values) < 1
    assert values == pytest.approx([t.value / 100 for t in whole.trials[:3]], abs=1e-12)
    resumed = tune(request(tmp_path, "old.yaml", budget=6)).outcome
    assert resumed.resumed == 3 and resumed.ran == 3 and resumed.best.value > 1
    assert [t.values for t in resumed.trials] == [t.values for t in whole.trials]
    for a, b in zip(resumed.trials, whole.trials, strict=True):
        assert a.value == pytest.approx(b.value, abs=1e-9)
        assert a.record["HOTA"] == pytest.approx(b.record["HOTA"], abs=1e-9)
        assert a.record["FP"] == b.record["FP"] and a.record["latency"] == b.record["latency"]
    units, values = _stored_values(tmp_path / "old.optuna.journal")
    assert units is None and len(values) == 6 and max(values) < 1   # added as fractions


def test_ctrl_c_on_the_command_then_the_same_command_resumes(tmp_path):
    args = [sys.executable, "-c", "import sys; from sim.cli import main; sys.exit(main())",
            "tune", "--detections", str(SECOND), "--calib",
            str(KITTI / "calib"), "--split", SPLIT, "--preset", "second", "--set",
            "output=online", "--budget", "4", "--workers", "2", "--out",
            str(tmp_path / "c.yaml")]
    from child_signals import default_signals

    # the default handlers, also when the suite runs with SIGINT ignored (`make test &`)
    p = subprocess.Popen(args, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                         cwd=REPO, preexec_fn=default_signals)
    for line in p.stderr:
        if line.lstrip().startswith("1/"):      # the first completed trial
            p.send_signal(signal.SIGINT)
            break
    err = p.stderr.read()
    assert p.wait() == 130, err
    assert "run the same command again to resume" in err
    done = subprocess.run(args, capture_output=True, text=True, cwd=REPO)
    assert done.returncode == 0, done.stderr
    assert "4 of budget 4 done" in done.stdout and "from an earlier start" in done.stdout
    assert (tmp_path / "c.yaml").is_file() and (tmp_path / "c.png").is_file()


# ----------------------------------------------------------------------------------------
# simulated data, pools

def test_a_simulated_search_from_a_study_file(tmp_path):
    study = tmp_path / "s.yaml"
    study.write_text("name: tiny\nscenarios: [ghost_storm]\nseeds: [0]\nset: {duration: 2.0}\n")
    res = tune(TuneRequest(out=tmp_path / "sim.yaml", preset="second",
                           sets={"output": "online"}, study=study, budget=3, workers=1,
                           fields=("alpha_legit", "score_floor"), figure=False))
    o = res.outcome
    assert res.data["kind"] == "simulated" and res.data["profile"] == "second"
    assert o.best.value >= o.start.value and "ghost_frames_reported" in o.best.record
    from sim.trackers.preset_file import read_preset_file

    cfg = read_preset_file(res.preset_file).config
    assert cfg.alpha_legit == o.best.values["alpha_legit"] and cfg.output == "online"


def test_local_pool_scores_as_this_process_does(tmp_path):
    from sim.tune.objective import kitti_task
    from sim.tune.workers import InProcess, LocalPool

    base = preset("second", output="online")
    task, _, _ = kitti_task(SECOND, None, KITTI / "calib", None, SPLIT, base, "HOTA")
    values = [{"alpha_legit": 2.0}, {"alpha_legit": 5.0, "sigma": 2.0}, {"alpha_conf": -1.5}]
    here, pool = InProcess(task), LocalPool(task, 2)
    try:
        a = [{k: v for k, v in r.items() if k != "seconds"} for r in here.evaluate(values)]
        b = [{k: v for k, v in r.items() if k != "seconds"} for r in pool.evaluate(values)]
    finally:
        here.close()
        pool.close()
    assert a == b and a[0]["HOTA"] != a[1]["HOTA"]


@pytest.mark.slow
def test_ray_actors_give_the_same_trials_as_the_local_pool(tmp_path):
    pytest.importorskip("ray")
    local = tune(request(tmp_path, "l.yaml", budget=4, workers=2)).outcome
    ray_ = tune(request(tmp_path, "r.yaml", budget=4, workers=2, executor="ray")).outcome
    assert trial_values(local) == trial_values(ray_)


# ----------------------------------------------------------------------------------------
# bad input: one line, exit 2

def _no_common(tmp_path):
    d = tmp_path / "det"
    d.mkdir()
    (d / "0002.txt.gz").write_bytes((SECOND / "0002.txt.gz").read_bytes())
    return ["--detections", str(d), "--split", "0003,0017"]


@pytest.mark.parametrize("extra, message", [
    (["--fields", ""], "empty search space"),
    (["--fields", "association"], "not a threshold"),
    (["--set", "sigma=2", "--fields", "sigma"], "fixed by --set"),
    (["--budget", "0"], "--budget 0"),
    (["--objective", "speed"], "--objective speed"),
    (["--range", "sigma=4"], "FIELD=LOW:HIGH"),
    ("no-common", "no sequence in common"),
    (["--scenarios", "ghost_storm"], "one of the two"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, extra, message):
    base = ["tune", "--preset", "second", "--out", str(tmp_path / "x.yaml")]
    if extra == "no-common":
        argv = base + _no_common(tmp_path)
    else:
        argv = base + ["--detections", str(SECOND), "--split", SPLIT] + extra
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err
    assert not (tmp_path / "x.yaml").exists() and not (tmp_path / "x.optuna.journal").exists()


def test_ctrl_c_inside_a_journal_write_waits_for_it_and_leaves_no_lock(tmp_path, monkeypatch):
    """The race behind an exit 2 seen under load: Ctrl-C while Optuna holds its journal lock.
    Forced here: SIGINT arrives inside the lock's release (before its rename). Unguarded,
    Optuna 5.0 raises FileNotFoundError instead of KeyboardInterrupt and leaves the lock;
    `held_signals` (what run_search wraps its journal writes in) lets the write finish, then
    raises the KeyboardInterrupt."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)   # as in a foreground shell
    try:
        _journal_write_interrupted(tmp_path, monkeypatch)
    finally:
        signal.signal(signal.SIGINT, old)


def _journal_write_interrupted(tmp_path, monkeypatch):
    import optuna
    import optuna.storages.journal._file as journal_file
    from optuna.storages.journal import JournalFileBackend

    from sim.study.executors import held_signals

    db = tmp_path / "s.optuna.journal"
    storage = optuna.storages.JournalStorage(JournalFileBackend(str(db)))
    study = optuna.create_study(storage=storage, study_name="s")
    real_rename = os.rename

    def rename_after_ctrl_c(src, dst):
        if str(src).endswith(journal_file.LOCK_FILE_SUFFIX):
            signal.raise_signal(signal.SIGINT)
        real_rename(src, dst)

    monkeypatch.setattr(journal_file.os, "rename", rename_after_ctrl_c)
    with pytest.raises(FileNotFoundError):          # what Optuna does unguarded
        study.enqueue_trial({})
    monkeypatch.setattr(journal_file.os, "rename", real_rename)
    Path(str(db) + journal_file.LOCK_FILE_SUFFIX).unlink()    # the lock it left behind
    monkeypatch.setattr(journal_file.os, "rename", rename_after_ctrl_c)
    with pytest.raises(KeyboardInterrupt):
        with held_signals():
            study.enqueue_trial({})
    monkeypatch.setattr(journal_file.os, "rename", real_rename)
    assert not Path(str(db) + journal_file.LOCK_FILE_SUFFIX).exists()
    assert len(study.get_trials()) == 2             # both writes reached the journal
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_held_signals_without_a_signal_changes_nothing():
    from sim.study.executors import held_signals

    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with held_signals():
        x = 1
    assert x == 1 and (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
