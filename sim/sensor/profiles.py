"""Detector profiles by name: which profile a scenario's `noise.profile` names, and which
simulated detector draws from it.

`PROFILES` holds the built-in ones, read on first use: the detectors' labelled fits
(data/profiles/<name>.yaml, `robmot fit-profile` on train-minus-val; VirConv derived from
PV-RCNN; sim/sensor/fitted.py) and, as "<name>-em", the retired score-histogram profiles of the
first testbed (sim/sensor/em, imported only when one is named). Any other name is a fitted
profile file (`resolve_profile_path`).
"""
from __future__ import annotations

import importlib
from dataclasses import replace
from pathlib import Path

import numpy as np

from sim.base.errors import ConfigError
from sim.base.fields import config_from_dict
from sim.base.paths import REPO_ROOT
from sim.sensor.config import FITTED_PROFILES, PROFILE_NAMES, NoiseConfig, SensorConfig
from sim.sensor.detector import FittedDetector, xy_sigma
from sim.sensor.fitted import read_profile
from sim.sensor.tables import LEVELS, cdf, quantile

__all__ = ["PROFILES", "get_profile", "make_detector", "jitter_sigma", "noise_from_dict",
           "resolve_profile_path", "LEVELS", "cdf", "quantile"]


def _is_em(name) -> bool:
    """A built-in name of the retired model (sim/sensor/em): "<name>-em"."""
    return name in PROFILE_NAMES and name not in FITTED_PROFILES


def _em(module: str):
    """A module of the retired model, imported when an "-em" profile is named and not before:
    the live model never loads it (start-up time, and no tie from the live model to it)."""
    return importlib.import_module(f"sim.sensor.em.{module}")


class _Profiles(dict):
    """Built-in profiles by name, read on first use: the detectors' labelled fits
    (data/profiles/<name>.yaml, `robmot fit-profile` on train-minus-val; VirConv derived from
    PV-RCNN) and the older unlabelled score-histogram profiles as "<name>-em"."""

    FITTED = FITTED_PROFILES

    def __init__(self):
        super().__init__()
        self._names = list(PROFILE_NAMES)

    def __contains__(self, name) -> bool:
        return name in self._names

    def __iter__(self):
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)

    def keys(self):
        return list(self._names)

    def items(self):
        return [(n, self[n]) for n in self._names]

    def values(self):
        return [self[n] for n in self._names]

    def __getitem__(self, name):
        if name not in self._names:
            raise KeyError(name)
        if not dict.__contains__(self, name):
            if _is_em(name):
                dict.__setitem__(self, name, _em("profiles").LEGACY_PROFILES[name[:-3]])
            else:

                dict.__setitem__(self, name, read_profile(REPO_ROOT / "data" / "profiles"
                                                          / f"{name}.yaml"))
        return dict.__getitem__(self, name)


PROFILES = _Profiles()


def get_profile(name: str):
    """A built-in profile by name, or a fitted profile file (a path, sim.sensor.fitted)."""
    if name in PROFILES:
        return PROFILES[name]
    return read_profile(resolve_profile_path(name))


def make_detector(sensor: SensorConfig, noise: NoiseConfig, rngs: dict):
    """The simulated detector of `noise.profile` (stages 2-7 of SensorModel.observe): a
    FittedDetector, or for an "-em" name the retired model's EmDetector."""
    profile = get_profile(noise.profile)
    if _is_em(noise.profile):
        return _em("detector").EmDetector(sensor, noise, profile, rngs)
    return FittedDetector(sensor, noise, profile, rngs)


def jitter_sigma(noise: NoiseConfig, r) -> np.ndarray:
    """(M,2) per-axis σ of the position jitter `noise.profile` draws at range r [m]: a fitted
    profile's range model times its error scale (the spread of what it draws), an "-em"
    profile's σ0·scale·(1 + k·r)."""
    profile = get_profile(noise.profile)
    if _is_em(noise.profile):
        return _em("noise").position_sigma(profile, noise, r)
    return xy_sigma(profile, noise, r) * profile.localisation.scale_at(r)[:, None]


# ----------------------------------------------------------------------------------------
# the `noise:` mapping's loader (it reads the profile file a scenario names)

def noise_from_dict(d: dict | None, where: str) -> NoiseConfig:
    """The scenario's `noise:` mapping as a NoiseConfig (missing fields take defaults).

    A profile that is not a built-in name is a file: absolute, or relative to the current
    folder, the scenario file's folder or the repository (tried in that order); it is read and
    checked here, and kept as a path relative to the repository when it lies inside it."""
    cfg = config_from_dict(NoiseConfig, d, where, "noise")
    if cfg.profile not in PROFILES:
        path = resolve_profile_path(cfg.profile, where)
        read_profile(path)                      # one error naming the file and the field
        cfg = replace(cfg, profile=_shown_path(path))
    return cfg


def resolve_profile_path(name: str, where: str = ""):
    """The profile file `name` names (see noise_from_dict); ConfigError when none exists."""
    p = Path(name)
    tries = [p] if p.is_absolute() else [Path.cwd() / p] + \
        ([Path(where).parent / p] if where and not where.startswith("<") else []) + \
        [REPO_ROOT / p]
    for t in tries:
        if t.is_file():
            return t.resolve()
    raise ConfigError(where or "<noise>", "noise.profile", "a built-in profile name or an "
                      f"existing profile file (tried {', '.join(str(t) for t in tries)})", name)


def _shown_path(path) -> str:
    try:
        return str(path.relative_to(REPO_ROOT.resolve()))
    except ValueError:
        return str(path)
