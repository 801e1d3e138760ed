"""Localisation.volatility: the per-object error scale shared by the seven jitter latents.
Its CDF, its fit recovering a known κ, what the simulated detector draws with it, and a profile
without it drawing as before."""
from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from scipy.special import ndtr, ndtri

from sim.base.errors import ConfigError
from sim.base.paths import REPO_ROOT
from sim.fit.volatility import VOL_LAGS, fit_volatility
from sim.sensor.fitted import STILL, Persistence, read_profile, volatile_cdf

PROFILES = REPO_ROOT / "data" / "profiles"


def test_volatile_cdf_is_the_cdf_of_the_scaled_normal():
    x = np.linspace(-4, 4, 17)
    np.testing.assert_allclose(volatile_cdf(x, 0.0), ndtr(x), atol=1e-15)
    rng = np.random.default_rng(1)
    for kappa in (0.2, 0.5, 1.0):
        s = np.exp(kappa * rng.standard_normal(400_000)) * rng.standard_normal(400_000)
        emp = (s[:, None] <= x[None, :]).mean(axis=0)
        np.testing.assert_allclose(volatile_cdf(x, kappa), emp, atol=3e-3)
        # so the tables' levels stay uniform: the marginals of every error channel are kept
        u = volatile_cdf(s, kappa)
        assert np.quantile(u, [0.1, 0.5, 0.9]) == pytest.approx([0.1, 0.5, 0.9], abs=5e-3)
        # heavier tails than a normal of the same median spread
        assert volatile_cdf(-3.0, kappa) > ndtr(-3.0)


def _synthetic(kappa: float, rho_v: float, n_tracks: int = 300, length: int = 60, seed: int = 0):
    """Normal scores of 7 channels along label tracks drawn from the model itself: channels AR(1)
    with ρ = 0.7, independent, sharing v (AR(1), ρ_v), clipped as the data's."""
    rng = np.random.default_rng(seed)
    rho = 0.7
    z = np.empty((n_tracks, length, 7))
    v = np.empty((n_tracks, length))
    z[:, 0], v[:, 0] = rng.standard_normal((n_tracks, 7)), rng.standard_normal(n_tracks)
    for t in range(1, length):
        z[:, t] = rho * z[:, t - 1] + math.sqrt(1 - rho ** 2) * rng.standard_normal((n_tracks, 7))
        v[:, t] = rho_v * v[:, t - 1] + math.sqrt(1 - rho_v ** 2) * rng.standard_normal(n_tracks)
    e = np.exp(kappa * v)[..., None] * z
    ns = np.clip(ndtri(volatile_cdf(e, kappa)), -ndtri(0.995), ndtri(0.995)).reshape(-1, 7)
    seq = np.zeros(ns.shape[0], np.int64)
    ident = np.repeat(np.arange(n_tracks), length)
    frame = np.tile(np.arange(length), n_tracks)
    return ns, seq, frame, ident, [Persistence(1.0, rho, 0.0)] * 7, np.eye(7)


@pytest.mark.parametrize("kappa, rho_v", [(0.4, 0.999), (0.25, 0.95)])
def test_fit_volatility_recovers_a_known_scale(kappa, rho_v):
    ns, seq, frame, ident, pers, corr = _synthetic(kappa, rho_v)
    k, p, summary = fit_volatility(ns, seq, frame, ident, pers, corr)
    assert k == pytest.approx(kappa, abs=0.07)
    assert p.acf(10) == pytest.approx(rho_v ** 10, abs=0.15)
    assert summary["magnitude_cross_mean_drawn"] == pytest.approx(
        summary["magnitude_cross_mean_real"], abs=0.03)
    assert len(summary["magnitude_lag1_real"]) == 7 and VOL_LAGS[0] == 1


def test_fit_volatility_finds_none_in_plain_gaussian_errors():
    ns, seq, frame, ident, pers, corr = _synthetic(0.0, 0.9)
    k, p, _ = fit_volatility(ns, seq, frame, ident, pers, corr)
    assert k <= 0.08
    if k == 0.0:
        assert p == STILL


def _profile(tmp_path, edit, name="p"):
    d = yaml.safe_load((PROFILES / "pvrcnn.yaml").read_text())
    edit(d["localisation"])
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(d, sort_keys=False))
    return path


def _errors(profile_path, seed: int = 3, frames: int = 40, cars: int = 60):
    """|x error| / σ(r) of `cars` static cars at 20 m seen for `frames` frames: (cars, frames)."""
    from sim.base.frames import KIND_CODE, ORIGIN_TRUE, TruthFrame
    from sim.sensor import SensorModel
    from sim.sensor.config import NoiseConfig, SensorConfig

    loc = read_profile(profile_path).localisation
    model = SensorModel(SensorConfig(), NoiseConfig(profile=str(profile_path),
                                                    ghost_birth_rate=0.0, clutter_rate=0.0,
                                                    duplicate_prob=0.0),
                        [], np.random.SeedSequence(seed))
    ang = np.linspace(-0.5, 0.5, cars)
    xyz = np.column_stack([20 * np.cos(ang), 20 * np.sin(ang), np.full(cars, -0.98)])
    out = np.full((cars, frames), np.nan)
    sig = math.sqrt(loc.var_x_m2 + loc.var_x_r2 * 400)
    for t in range(frames):
        tf = TruthFrame(frame=t, t=0.1 * t, ids=np.arange(cars, dtype=np.int64), xyz=xyz,
                        lwh=np.tile([4.5, 1.8, 1.5], (cars, 1)), yaw=np.zeros(cars),
                        velocity=np.zeros((cars, 2)),
                        kind=np.full(cars, KIND_CODE["car"], np.int8), ego_pose=np.eye(4))
        f = model.observe(tf)
        m = f.origin == ORIGIN_TRUE
        ids = f.truth_id[m]
        out[ids, t] = np.abs(f.detections.xyz[m, 0] - xyz[ids, 0]) / sig
    return out


def test_a_volatile_profile_keeps_a_car_badly_placed(tmp_path):
    calm = _profile(tmp_path, lambda d: [d.pop(k) for k in ("volatility",
                                                            "persistence_volatility")], "calm")
    wild = _profile(tmp_path, lambda d: d.update(volatility=1.0), "wild")
    a, b = _errors(calm), _errors(wild)
    # the spread of a car's mean |error| over its frames is wider with a per-object scale
    ra, rb = (np.nanstd(np.nanmean(x, axis=1)) / np.nanmean(x) for x in (a, b))
    assert rb > 1.5 * ra
    # and, the tables being unchanged, the median error stays (the marginals are kept)
    assert np.nanmedian(b) == pytest.approx(np.nanmedian(a), rel=0.25)


def test_a_profile_without_volatility_reads_as_kappa_0_and_bad_values_name_the_field(tmp_path):
    plain = read_profile(_profile(tmp_path, lambda d: [d.pop(k) for k in (
        "volatility", "persistence_volatility")], "plain"))
    loc = plain.localisation
    assert loc.volatility == 0.0 and loc.persistence_volatility == STILL
    assert "volatility" not in plain.to_dict()["localisation"]
    bad = _profile(tmp_path, lambda d: d.update(volatility=-0.1), "bad")
    with pytest.raises(ConfigError) as e:
        read_profile(bad)
    assert e.value.field == "localisation.volatility" and str(bad) in str(e.value)
