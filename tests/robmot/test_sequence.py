"""robmot.track_sequence (a whole sequence in one call) and where its kernels come from.

- the compiled sequence kernel gives the rows of stepping a numpy Tracker frame by frame,
  for every preset and switch, with ego poses, unsorted input and empty frames;
- the rows are exactly Tracker.step's matched rows with the output mode applied;
- the ahead-of-time module (robmot/_aot.py) is built, fresh, and equals numba's JIT;
  a stale one is never used.
"""
import shutil
from pathlib import Path

import numpy as np
import pytest

from robmot import Detections, Tracker, TrackRows, preset, track_sequence
from robmot.tracker import finalize_output
from robmot.types import _TRACK_ARRAYS

pytest.importorskip("numba")
from test_fast import PRESETS, random_poses, random_stream  # noqa: E402

from robmot import _fast, _kernels, _sources  # noqa: E402

FLOAT_ROWS = ("xyz", "lwh", "yaw", "certainty")
EXACT_ROWS = ("frame", "ids", "det_index", "confirmed", "matched", "reported")


def flatten(frames):
    """Per-frame Detections -> (frame, xyz, lwh, yaw, score) of the whole sequence."""
    frame = np.concatenate([np.full(len(d), t) for t, d in enumerate(frames)]).astype(np.int64)
    cat = lambda name: np.concatenate([getattr(d, name) for d in frames])  # noqa: E731
    return frame, cat("xyz"), cat("lwh"), cat("yaw"), cat("score")


def assert_same_rows(a: TrackRows, b: TrackRows):
    assert len(a) == len(b)
    for name in EXACT_ROWS:
        np.testing.assert_array_equal(getattr(b, name), getattr(a, name), err_msg=name)
    for name in FLOAT_ROWS:
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=0, atol=1e-9,
                                   err_msg=name)


def both(config, frames, poses=None, **kw):
    args = flatten(frames)
    n = len(frames)
    pose = None if poses is None else np.asarray(poses)
    a = track_sequence(*args, config, n_frames=n, ego_pose=pose, backend="numpy", **kw)
    b = track_sequence(*args, config, n_frames=n, ego_pose=pose, backend="numba", **kw)
    assert_same_rows(a, b)
    return b


# ---- kernel == reference -------------------------------------------------------------------
@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("assoc", ["hungarian", "greedy"])
@pytest.mark.parametrize("validity", [True, False])
def test_sequence_kernel_equals_stepping_the_numpy_tracker(name, assoc, validity):
    seed = PRESETS.index(name) * 4 + (assoc == "greedy") * 2 + validity
    frames = random_stream(seed, frames=120)
    rows = both(preset(name, association=assoc, use_validity=validity), frames,
                random_poses(seed, len(frames)))
    assert len(rows) > 1000 and rows.reported.any()
    # the validity mechanism holds tracks back; the baseline reports every gated track
    assert rows.reported.all() != validity


@pytest.mark.parametrize("overrides", [
    dict(report_box="detection"), dict(report_coasting=True), dict(output="retrospective"),
    dict(output="retrospective", report_coasting=True), dict(validity_score="code"),
    dict(certainty_as="std"), dict(hungarian_cost="max_matches"), dict(use_dt_noise=False),
])
def test_sequence_kernel_equals_reference_with_switches(overrides):
    frames = random_stream(41, frames=100)
    rows = both(preset("second", **overrides), frames)
    if overrides.get("report_coasting"):
        assert not rows.matched.all() and (rows.det_index[~rows.matched] == -1).all()
    else:
        assert rows.matched.all()


def test_sequence_with_empty_frames_growth_and_the_grid():
    frames = random_stream(3, frames=30, n_cars=5, n_clutter=0)
    frames[5:9] = [Detections.empty()] * 4
    frames += random_stream(4, frames=20, n_cars=200, n_clutter=100, span=120.0)
    frames += [Detections.empty()] * 3          # trailing frames without boxes
    rows = both(preset("casa"), frames)
    assert rows.frame.max() < len(frames) - 3


# ---- the rows' meaning ---------------------------------------------------------------------
@pytest.mark.parametrize("output", ["online", "retrospective"])
def test_rows_are_the_matched_tracks_of_each_step_with_the_output_mode(output):
    cfg = preset("pointrcnn", output=output)
    frames = random_stream(5, frames=80)
    history = []
    tracker = Tracker(cfg)
    for d in frames:
        h = tracker.step(d)
        history.append(h.take(h.matched))
    history = finalize_output(history, cfg)
    rows = track_sequence(*flatten(frames), cfg)
    np.testing.assert_array_equal(rows.frame, np.concatenate(
        [np.full(len(h), t) for t, h in enumerate(history)]))
    for name in ("ids", "xyz", "lwh", "yaw", "certainty", "confirmed", "reported"):
        np.testing.assert_allclose(getattr(rows, name),
                                   np.concatenate([getattr(h, name) for h in history]),
                                   rtol=0, atol=1e-9, err_msg=name)
    starts = np.cumsum([0] + [len(d) for d in frames])
    np.testing.assert_array_equal(rows.det_index, np.concatenate(
        [starts[t] + h.det_index for t, h in enumerate(history)]))
    if output == "retrospective":        # rows before confirmation are reported too
        assert (rows.reported & ~rows.confirmed).any()
    else:
        np.testing.assert_array_equal(rows.reported, rows.confirmed)


def test_interleaved_frames_give_the_same_tracks_and_det_index_names_input_rows():
    cfg = preset("casa", report_box="detection")
    frames = random_stream(8, frames=60)
    frame, xyz, lwh, yaw, score = flatten(frames)
    ref = track_sequence(frame, xyz, lwh, yaw, score, cfg)
    # frames interleaved at random; within a frame the input order is the detection order
    # (it decides which new track gets which id), so it is kept
    keys = np.random.default_rng(0).random(frame.size)
    for t in range(len(frames)):
        keys[frame == t] = np.sort(keys[frame == t])
    perm = np.argsort(keys)
    assert (np.diff(frame[perm]) < 0).any()
    got = track_sequence(frame[perm], xyz[perm], lwh[perm], yaw[perm], score[perm], cfg)
    for name in ("frame", "ids", "xyz", "certainty", "reported"):
        np.testing.assert_array_equal(getattr(got, name), getattr(ref, name))
    np.testing.assert_array_equal(perm[got.det_index], ref.det_index)
    # with report_box=detection a matched, not newborn row is its detection's box
    old = np.r_[False, got.ids[1:] == got.ids[:-1]]   # not the track's first row
    d = got.det_index
    np.testing.assert_array_equal(got.xyz[old], xyz[perm][d[old]])
    np.testing.assert_array_equal(frame[perm][d], got.frame)


def test_empty_sequences():
    z3, z = np.zeros((0, 3)), np.zeros(0)
    for n in (None, 0, 7):
        rows = track_sequence(np.zeros(0, int), z3, z3, z, z, preset("casa"), n_frames=n)
        assert len(rows) == 0 and rows.n_tracks == 0 and rows.xyz.shape == (0, 3)


@pytest.mark.parametrize("kwargs, message", [
    (dict(frame=np.array([0, -1])), "frame numbers must be 0 to"),
    (dict(frame=np.array([0.0, 1.0])), "1-D integer array"),
    (dict(frame=np.array([0, 1, 2])), "3 frame numbers for 2 boxes"),
    (dict(n_frames=1), "n_frames=1 but a box is in frame 1"),
    (dict(ego_pose=np.zeros((3, 4, 4))), r"ego_pose must have shape \(2, 4, 4\)"),
])
def test_track_sequence_rejects_bad_input(kwargs, message):
    args = dict(frame=np.array([0, 1]), xyz=np.zeros((2, 3)), lwh=np.ones((2, 3)),
                yaw=np.zeros(2), score=np.ones(2), config=preset("casa"))
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        track_sequence(**args)


# ---- where the kernels come from -----------------------------------------------------------
@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler to build the AOT module")
def test_the_ahead_of_time_kernels_are_built_and_used():
    """`make setup` builds robmot/_fast_aot from the current sources (python -m robmot._aot)."""
    k = _kernels.kernels()
    assert k.origin == "aot", k.note


def _aot_module():
    if _kernels.kernels().origin != "aot":
        pytest.skip("the ahead-of-time module is not built or stale")
    from robmot import _fast_aot
    return _fast_aot


def test_ahead_of_time_kernels_equal_the_jit():
    aot = _aot_module()
    frames = random_stream(12, frames=80)
    frame, xyz, lwh, yaw, score = flatten(frames)
    bounds = np.searchsorted(frame, np.arange(len(frames) + 1)).astype(np.int64)
    from robmot.kalman import detection_noise

    for cfg in (preset("casa"), preset("second", association="greedy", report_coasting=True),
                preset("pvrcnn", dt_model="range", dt_var_x_r2=2e-5, dt_var_y_r2=8e-6)):
        tr = Tracker(cfg, backend="numpy")
        prm, flags = _kernels.parameters(cfg, tr.kf)
        rng_noise = cfg.dt_model == "range"
        noise = detection_noise(cfg, xyz, 0.0) if rng_noise else np.zeros((0, 2))
        args = (xyz, lwh, yaw, score, noise, bounds, prm, flags)
        a, b = aot.sequence_kernel(*args), _fast.sequence_kernel(*args)
        assert a[3] == b[3] and a[0].shape[0] > 1000
        for x, y in zip(a[:3], b[:3], strict=False):
            np.testing.assert_array_equal(x, y)
        # the per-frame kernel, through two backends that differ only in the kernel
        fa, fb = _kernels.FastBackend(cfg, tr.kf), _kernels.FastBackend(cfg, tr.kf)
        fb._step = _fast.step_kernel
        assert fa._step is aot.step_kernel
        for d in frames:
            nz = detection_noise(cfg, d.xyz, 0.0) if rng_noise else np.zeros((0, 2))
            ta, tb = fa.step(d.xyz, d.lwh, d.yaw, d.score, nz), \
                fb.step(d.xyz, d.lwh, d.yaw, d.score, nz)
            assert ta.frame == tb.frame
            for name in _TRACK_ARRAYS:
                np.testing.assert_array_equal(getattr(ta, name), getattr(tb, name))


def test_a_stale_ahead_of_time_module_is_not_used(monkeypatch):
    _aot_module()
    monkeypatch.setattr(_kernels, "source_key", lambda: -1)
    _kernels.kernels.cache_clear()
    try:
        k = _kernels.kernels()
        assert k.origin == "jit" and "other kernel sources" in k.note
        monkeypatch.setenv("ROBMOT_KERNELS", "aot")
        _kernels.kernels.cache_clear()
        with pytest.raises(ImportError, match="python -m robmot._aot"):
            _kernels.kernels()
        monkeypatch.setenv("ROBMOT_KERNELS", "fast")
        _kernels.kernels.cache_clear()
        with pytest.raises(ValueError, match="auto, aot or jit"):
            _kernels.kernels()
    finally:
        monkeypatch.undo()
        _kernels.kernels.cache_clear()
    assert _kernels.kernels().origin == "aot"


@pytest.mark.parametrize("error, why", [
    (ModuleNotFoundError("No module named 'robmot._fast_aot'"), "is not built"),
    (ImportError("undefined symbol: foo"), "does not load (undefined symbol: foo)"),
])
def test_a_missing_or_broken_ahead_of_time_module_falls_back_to_the_jit(monkeypatch, error, why):
    def fail(name):
        raise error

    monkeypatch.setattr(_kernels.importlib, "import_module", fail)
    _kernels.kernels.cache_clear()
    try:
        assert _kernels.ahead_of_time() == (None, f"robmot/_fast_aot {why}")
        k = _kernels.kernels()
        assert k.origin == "jit" and k.step is _fast.step_kernel and why in k.note
    finally:
        monkeypatch.undo()
        _kernels.kernels.cache_clear()


def test_every_kernel_file_is_a_source_of_the_ahead_of_time_module():
    """An edit to any file of robmot/_fast/ makes the ahead-of-time module stale (its key) and
    rebuilds it (Makefile KERNEL_SOURCES)."""
    root = Path(_kernels.__file__).resolve().parents[1]
    files = {f"_fast/{p.name}" for p in (root / "robmot" / "_fast").glob("*.py")}
    assert files <= set(_sources._SOURCES)
    assert all((root / "robmot" / name).is_file() for name in _sources._SOURCES)
    make = (root / "Makefile").read_text()
    line = next(ln for ln in make.splitlines() if ln.startswith("KERNEL_SOURCES :="))
    assert "$(wildcard robmot/_fast/*.py)" in line
    for name in _sources._SOURCES:
        assert name.startswith("_fast/") or f"robmot/{name}" in line, name


@pytest.mark.parametrize("cfg", [
    preset("casa"),
    preset("second", use_validity=False, association="greedy", report_coasting=True,
           baseline_max_age=7, hungarian_cost="max_matches", bounds="code", dt_model="range",
           validity_score="code", report_box="detection", certainty_as="std", r_var=0.5),
])
def test_the_parameter_record_survives_the_flat_arguments(cfg):
    """robmot.params.flatten (Python) and unflatten (the kernels' entry points) agree field by
    field: the entry points' flat arguments carry the named record unchanged."""
    from robmot._fast.frame import unflatten
    from robmot.params import Params, flatten, kernel_params

    p = kernel_params(cfg, Tracker(cfg, backend="numpy").kf)
    q = unflatten(*flatten(p))
    assert type(q) is Params and q._fields == p._fields
    for name in Params._fields:
        a, b = getattr(p, name), getattr(q, name)
        np.testing.assert_array_equal(np.asarray(b), np.asarray(a), err_msg=name)
        assert (np.asarray(a).dtype.kind == "f") == (np.asarray(b).dtype.kind == "f"), name
    if cfg.association == "greedy":
        assert q.greedy and q.range_noise and not q.use_validity and q.baseline_max_age == 7
