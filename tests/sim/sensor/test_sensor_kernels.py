"""The fitted detector's compiled kernels (sim/sensor/kernels.py) give the numbers its numpy
code gave, bit for bit: each kernel against that code (kept in reference_detector.py) on random
inputs (hypothesis) and the built-in profiles' tables, and whole SensorModel runs of every
fitted profile with the old code patched back in, frame by frame, byte for byte."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as hst
from numba import njit

import sim.sensor.detector as detector
import sim.sensor.model as model
from sim.base.frames import KIND_CODE, TruthFrame
from sim.sensor import PROFILES, NoiseConfig, SensorConfig, SensorModel
from sim.sensor.config import FITTED_PROFILES
from sim.sensor.detector import Latents, _arrays, true_scores
from sim.sensor.fitted import Persistence
from sim.sensor.kernels import as_generator, cell_quantiles, class_quantiles, generator_words
from sim.sensor.tables import _LEV, LEVELS
from tests.sim.sensor import reference_detector as ref

SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _levels(rng, n):
    """Uniform levels with the tables' own levels, 0 and 1 among them (exact knots)."""
    u = rng.random(n)
    pick = rng.random(n) < 0.2
    u[pick] = rng.choice(np.asarray(LEVELS), int(pick.sum()))
    return u


def _same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.dtype == b.dtype and a.shape == b.shape
    assert a.tobytes() == b.tobytes(), np.flatnonzero(a.ravel() != b.ravel())[:5]


@settings(max_examples=60, **SETTINGS)
@given(seed=hst.integers(0, 2**32 - 1), n=hst.integers(0, 300),
       name=hst.sampled_from(FITTED_PROFILES))
def test_table_lookups_equal_the_cell_by_cell_interp(seed, n, name):
    prof, rng = PROFILES[name], np.random.default_rng(seed)
    a = _arrays(prof)
    # ranges and visible fractions on and around the bins' edges, below the first, beyond
    r = np.concatenate([rng.uniform(-5, 120, n), a.ts_range, a.det_range])[:max(n, 1)]
    vis = np.concatenate([rng.uniform(-0.1, 1.1, n), a.ts_visible, a.loc_visible])[:r.size]
    level = _levels(rng, r.size)
    _same(true_scores(prof, r, vis, level), ref.true_scores(prof, r, vis, level))
    u = np.column_stack([_levels(rng, r.size) for _ in range(7)])
    _same(cell_quantiles(a.loc_q, _LEV, a.loc_level, level, a.loc_visible, vis, u),
          ref.loc_errors(prof, level, vis, u))
    tables = np.array([gc.scores for gc in prof.false_boxes.ghost_classes], np.float64)
    cls = rng.integers(0, tables.shape[0], r.size)
    _same(class_quantiles(tables, _LEV, cls, level),
          ref.ghost_scores(list(tables), cls.astype(float), level))


def test_a_nan_falls_in_the_last_bin_as_numpy_sorts_it():
    prof = PROFILES["casa"]
    r = np.array([np.nan, 10.0, np.inf, -np.inf])
    vis = np.array([0.5, np.nan, 1.0, 0.0])
    level = np.array([0.3, 0.5, 0.7, 0.9])
    _same(true_scores(prof, r, vis, level), ref.true_scores(prof, r, vis, level))


persistence = hst.builds(Persistence, weight_slow=hst.floats(0, 1),
                         rho_slow=hst.floats(0, 0.999), rho_fast=hst.floats(0, 0.999))


@settings(max_examples=80, **SETTINGS)
@given(seed=hst.integers(0, 2**32 - 1), pers=hst.lists(persistence, min_size=1, max_size=3),
       n_frames=hst.integers(1, 25), n_ids=hst.integers(1, 30), corr=hst.booleans(),
       dup=hst.booleans())
def test_latents_equal_the_numpy_steps(seed, pers, n_frames, n_ids, corr, dup):
    """Ids come and go (gaps of several frames, new ids, an empty frame), frames skip; a
    repeated id in one frame (dup) is kept as numpy kept it."""
    rng = np.random.default_rng(seed)
    k = len(pers)
    c = None
    if corr and k > 1:
        m = rng.standard_normal((k, k + 1))
        cov = m @ m.T
        d = np.sqrt(np.diag(cov))
        c = cov / d[:, None] / d[None]
    new, old = Latents(pers, c), ref.Latents(pers, c)
    frame = 0
    for _ in range(n_frames):
        frame += int(rng.integers(1, 4))
        ids = np.sort(rng.choice(n_ids * 2, int(rng.integers(0, n_ids + 1)), replace=False))
        if dup and ids.size:
            ids = np.append(ids, ids[0])
        eps = rng.standard_normal((ids.size, 2 * k))
        _same(new.step(ids, frame, eps), old.step(ids, frame, eps))
        _same(new.ids, old.ids)
        _same(new.state, old.state)
        _same(new.last, old.last)


def _scene(rng, n_frames):
    """Truth frames of a moving ego among vehicles that come, go and come back."""
    pool = 40
    base = rng.uniform(-70, 70, (pool, 2))
    vel = rng.uniform(-8, 8, (pool, 2))
    kinds = rng.choice([KIND_CODE[k] for k in ("car", "parked", "van", "truck", "pedestrian")],
                       pool).astype(np.int8)
    frames = []
    for t in range(n_frames):
        on = np.flatnonzero(rng.random(pool) < 0.6)
        xy = base[on] + 0.1 * t * vel[on]
        pose = np.eye(4)
        pose[0, 3] = 0.8 * t
        c, s = np.cos(0.01 * t), np.sin(0.01 * t)
        pose[:2, :2] = [[c, -s], [s, c]]
        frames.append(TruthFrame(
            frame=t, t=0.1 * t, ids=on.astype(np.int64) + 1000,
            xyz=np.column_stack([xy, np.full(on.size, -1.0)]),
            lwh=np.tile([4.5, 1.8, 1.5], (on.size, 1)), yaw=rng.uniform(-3, 3, on.size),
            velocity=vel[on], kind=kinds[on], ego_pose=pose))
    return frames


def _run(frames, name, seed, noise, sensor=None):
    occ = [np.array([[20.0, 5.0], [24.0, 5.0], [24.0, 9.0], [20.0, 9.0]])]
    m = SensorModel(sensor or SensorConfig(fov_deg=360.0), NoiseConfig(profile=name, **noise),
                    occ, np.random.SeedSequence(seed))
    return [m.observe(tf) for tf in frames]


def _reference(monkeypatch):
    monkeypatch.setattr(detector, "Latents", ref.Latents)
    monkeypatch.setattr(detector, "true_scores", ref.true_scores)
    monkeypatch.setattr(detector.FittedDetector, "__call__", ref.call)
    monkeypatch.setattr(detector.FittedDetector, "jitter", ref.jitter, raising=False)
    monkeypatch.setattr(detector.FittedDetector, "duplicates", ref.duplicates, raising=False)
    monkeypatch.setattr(detector, "detection_probability", ref.detection_probability)
    monkeypatch.setattr(detector, "FittedGhosts", ref.FittedGhosts)
    monkeypatch.setattr(model, "_frame", ref.frame)


@pytest.mark.parametrize("name", FITTED_PROFILES)
@pytest.mark.parametrize("noise", [{}, dict(sigma_z=0.2, size_sigma_rel=0.05, yaw_sigma=0.1,
                                            score_range_slope=-0.02, ghost_score_band=(0.1, 0.6))])
def test_whole_runs_are_byte_identical_to_the_numpy_detector(monkeypatch, name, noise):
    _compare(monkeypatch, _scene(np.random.default_rng(7), 40), name, 11, noise)


@pytest.mark.parametrize("noise, sensor", [
    (dict(ghost_birth_rate=12.0, ghost_lifetime=6.0, ghost_appear_prob=0.5, ghost_min_gap=8.0,
          ghost_speed_max=3.0, sigma_x=0.3, sigma_scale=1.5, sigma_range_k=0.01,
          false_min_range=6.0), SensorConfig(fov_deg=90.0, fov_centre_deg=30.0)),
    (dict(ghost_birth_rate=20.0, ghost_min_gap=0.0), SensorConfig(fov_deg=120.0,
                                                                  range_max=50.0)),
    (dict(ghost_birth_rate=0.0, clutter_rate=0.0), SensorConfig()),
])
@pytest.mark.parametrize("seed", [0, 1])
def test_ghost_knobs_and_views_are_byte_identical(monkeypatch, noise, sensor, seed):
    _compare(monkeypatch, _scene(np.random.default_rng(seed), 50), "casa", seed, noise, sensor,
             min_boxes=50)


def _compare(monkeypatch, frames, name, seed, noise, sensor=None, min_boxes=400):
    new = _run(frames, name, seed, noise, sensor)
    with monkeypatch.context() as mp:
        _reference(mp)
        old = _run(frames, name, seed, noise, sensor)
    n_boxes = 0
    for a, b in zip(new, old, strict=True):
        for key in ("truth_id", "origin", "ghost_id", "visible", "evaluable"):
            _same(getattr(a, key), getattr(b, key))
        for key in ("xyz", "lwh", "yaw", "score"):
            _same(getattr(a.detections, key), getattr(b.detections, key))
        n_boxes += len(a.detections)
    assert n_boxes > min_boxes          # true boxes, ghosts, clutter: a real comparison


@settings(max_examples=100, **SETTINGS)
@given(keys=hst.lists(hst.integers(-5, 40), max_size=300))
def test_the_latents_sort_is_numpys_stable_argsort(keys):
    """Equal ids (a repeated id in one frame) keep their order, as numpy's stable sort."""
    from sim.sensor.kernels import _stable_order
    k = np.asarray(keys, np.int64)
    _same(_stable_order(k), np.argsort(k, kind="stable"))


@njit
def _draw_sample(words, n, lam):
    """Draws of the kinds the kernels make, in one order."""
    rng = as_generator(words)
    return (rng.random((n, 12)), rng.standard_normal((n, 4)), rng.poisson(lam, n),
            rng.random(n))


@settings(max_examples=20, **SETTINGS)
@given(seed=hst.integers(0, 2**32 - 1), n=hst.integers(0, 50), lam=hst.floats(0.0, 30.0))
def test_a_kernel_draws_numpys_numbers_from_the_generator_words(seed, n, lam):
    """A kernel given generator_words(rng) draws what rng draws, in the same order, and leaves
    rng where numpy's calls leave it (the next draws, in numpy, agree too)."""
    a, b = np.random.default_rng(seed), np.random.default_rng(seed)
    u, g, k, rows = _draw_sample(generator_words(a), n, lam)
    _same(u, b.random((n, 12)))
    _same(g, b.standard_normal((n, 4)))
    _same(k, b.poisson(lam, n))
    _same(rows, b.random(n))
    _same(a.standard_normal(7), b.standard_normal(7))


@pytest.mark.parametrize("detection, localisation", [
    (dict(score_coupling=0.4, score_from_margin=0.5),
     dict(volatility=0.0, error_scale_by_range=(), error_scale_range_edges_m=())),
    (dict(score_coupling=0.7), dict(error_scale=1.3, error_scale_by_range=(),
                                    error_scale_range_edges_m=())),
])
def test_the_profile_options_no_built_in_profile_sets_are_byte_identical(
        monkeypatch, detection, localisation):
    """Score coupling, the score from the margin, no volatility, one error scale: the kernels'
    branches the built-in profiles (all volatile, all scaled by range) do not take."""
    import dataclasses

    import sim.sensor.profiles as profiles
    base = PROFILES["casa"]
    prof = dataclasses.replace(
        base, detection=dataclasses.replace(base.detection, **detection),
        localisation=dataclasses.replace(base.localisation, **localisation))
    monkeypatch.setattr(profiles, "get_profile", lambda name: prof)
    _compare(monkeypatch, _scene(np.random.default_rng(3), 40), "casa", 5, {})


def test_expit_is_scipys():
    from scipy.special import expit

    from sim.sensor.kernels import _expit
    x = np.concatenate([np.random.default_rng(0).standard_normal(20000) * 4,
                        np.linspace(-800, 800, 20001), [0.0, -0.0, np.inf, -np.inf]])
    _same(np.array([_expit(v) for v in x]), expit(x))


@settings(max_examples=60, **SETTINGS)
@given(seed=hst.integers(0, 2**32 - 1), sizes=hst.lists(hst.integers(0, 30), min_size=4,
                                                        max_size=4))
def test_the_frames_join_is_numpys(seed, sizes):
    """Four stages' boxes joined by descending score, ties (equal scores, 0 and −0) in stage
    and row order, as numpy's stable argsort gives them."""
    from sim.sensor.boxes import Boxes
    rng = np.random.default_rng(seed)
    parts = []
    for m in sizes:
        f = rng.normal(0, 20, (m, 8))
        f[:, 7] = rng.choice([0.0, -0.0, 0.5, 1.0, -3.25, 7.0], m) if seed % 2 else \
            rng.normal(0, 1, m)
        parts.append(Boxes(f, rng.integers(-1, 50, (m, 3))))
    vis, ev = rng.random(5), rng.random(5) < 0.5
    a, b = model._frame(parts, vis, ev, 3), ref.frame(parts, vis, ev, 3)
    for key in ("truth_id", "origin", "ghost_id", "visible", "evaluable"):
        _same(getattr(a, key), getattr(b, key))
    for key in ("xyz", "lwh", "yaw", "score"):
        _same(getattr(a.detections, key), getattr(b.detections, key))
    assert a.frame == b.frame == 3


def test_a_copied_or_pickled_sensor_draws_from_its_own_generators():
    """The kernels draw through the generators' addresses: a deep copy or a pickle of a
    SensorModel takes its own (the copy's frames equal the original's, and drawing them
    leaves the original's generators alone)."""
    import copy
    import pickle
    frames = _scene(np.random.default_rng(4), 12)
    m = SensorModel(SensorConfig(fov_deg=360.0), NoiseConfig(profile="casa"), (),
                    np.random.SeedSequence(9))
    for tf in frames[:6]:
        m.observe(tf)
    twins = [copy.deepcopy(m), pickle.loads(pickle.dumps(m))]
    later = [[t.observe(tf) for tf in frames[6:]] for t in twins]
    mine = [m.observe(tf) for tf in frames[6:]]
    for other in later:
        for a, b in zip(mine, other, strict=True):
            _same(a.detections.xyz, b.detections.xyz)
            _same(a.detections.score, b.detections.score)
            _same(a.origin, b.origin)
    assert sum(len(a.detections) for a in mine) > 50
