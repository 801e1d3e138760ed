"""Scenario files: one declarative YAML per case, validated on load into a frozen `Scenario`.

    name: parked_drift
    description: what this scenario stresses
    seed: 0
    duration: 30.0        # [s]   n_frames = round(duration / dt); null: the source's own
                          #       length (a recorded sequence: sim.truth.base.OWN_LENGTH)
    dt: 0.1               # [s]
    source: {name: scripted, ...}           # the source's own settings (sim/truth/base.py)
    occluders: [{kind: building, polygon: [[x, y], ...]}]   # static BEV polygons, world [m]
    sensor: {...}                           # -> sim.sensor.sensor_from_dict
    noise: {profile: casa, ...}             # -> sim.sensor.noise_from_dict
    tracker: {name: robmot, preset: casa, set: {field: value}}
                                            # or config: FILE.yaml (a preset file, as
                                            # `robmot tune` writes; relative to this
                                            # file's folder) instead of preset:

`load_scenario(path_or_name, overrides)` applies `--set key=value` overrides (dotted paths,
values parsed as YAML scalars) to the file's mapping, then validates everything: a wrong
file raises ONE `sim.base.errors.ConfigError` naming the file, the field and what was expected.
A source factory is called once at load to validate its settings (factories are cheap; a
simulator starts only when its frames are read).
"""
from __future__ import annotations

import copy
import re
from dataclasses import asdict, dataclass, field, is_dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from robmot.config import PRESETS
from sim.base.errors import ConfigError, UserError
from sim.base.fields import MAX_SEED, Fields, _type_name
from sim.base.paths import REPO_ROOT, SCENARIO_DIR  # noqa: F401  (REPO_ROOT: re-exported)
from sim.io.files import plain, read_yaml_file, safe_load
from sim.trackers import check_settings, entry, uses_robmot_config
from sim.trackers.overrides import tracker_config
from sim.trackers.preset_file import read_preset_file, resolve_config_path
from sim.truth.base import OWN_LENGTH, SOURCES, get_source_factory

__all__ = ["Scenario", "Occluder", "load_scenario", "scenario_from_dict", "parse_override",
           "apply_override", "resolve_path", "tracker_config", "REPO_ROOT", "SCENARIO_DIR"]

# sizes bounded up front, so an absurd value is one error line, not a MemoryError minutes on
MAX_FRAMES = 100_000      # frames of one scenario (at 10 Hz: 2.8 hours)
MAX_DURATION = 10_000.0   # [s]


# --------------------------------------------------------------------------------------------
# the scenario
# --------------------------------------------------------------------------------------------
_TOP_KEYS = ("name", "description", "seed", "duration", "dt", "source", "occluders", "sensor",
             "noise", "tracker")
_TRACKER_KEYS = ("name", "preset", "config", "set")
OCCLUDER_KINDS = ("building", "wall", "vegetation", "other")


@dataclass(frozen=True, eq=False)
class Occluder:
    kind: str            # building | wall | vegetation | other
    polygon: np.ndarray  # (K,2) BEV vertices, world [m]


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario. `raw` is the file's mapping after overrides (what to_dict
    resolves)."""

    name: str
    description: str
    where: str                 # the file it came from (for messages)
    seed: int                  # root seed: np.random.SeedSequence(seed).spawn(...) per stage
    duration: float            # [s]
    dt: float                  # [s]
    n_frames: int              # round(duration / dt)
    source_name: str
    source_settings: dict      # the `source:` mapping minus `name`
    occluders: tuple[Occluder, ...]
    sensor: Any                # sim.sensor config (sensor_from_dict)
    noise: Any                 # sim.sensor noise config (noise_from_dict)
    tracker_name: str
    tracker_preset: str
    tracker_set: dict
    tracker_config: Any        # robmot.TrackerConfig = preset(preset).replace(**set)
    raw: dict = field(repr=False, default_factory=dict)

    def with_overrides(self, overrides) -> Scenario:
        """The same file with more `key=value` overrides applied (e.g. in a sweep)."""
        return scenario_from_dict(self.raw, where=self.where, overrides=overrides)

    def to_dict(self) -> dict:
        """The fully resolved configuration: every parameter and the seed."""
        return {
            "name": self.name, "description": self.description, "seed": self.seed,
            "duration": self.duration, "dt": self.dt, "n_frames": self.n_frames,
            "source": {"name": self.source_name, **copy.deepcopy(self.source_settings)},
            "occluders": [{"kind": o.kind, "polygon": o.polygon.tolist()} for o in self.occluders],
            "sensor": _config_dict(self.sensor), "noise": _config_dict(self.noise),
            "tracker": {"name": self.tracker_name, "preset": self.tracker_preset,
                        **self._config_file(), "set": dict(self.tracker_set),
                        # RobMOT's resolved configuration; a plugin tracker has its set only
                        "config": (self.tracker_config.to_dict() if self.robmot_tracker
                                   else None)},
        }

    @property
    def robmot_tracker(self) -> bool:
        """The tracker takes RobMOT's TrackerConfig (a built-in); else `tracker_set` holds
        its own settings."""
        return uses_robmot_config(self.tracker_name)

    def _config_file(self) -> dict:
        """{"config_file": path} when the tracker came from a preset file (tracker.config)."""
        path = (self.raw.get("tracker") or {}).get("config")
        return {"config_file": str(path)} if path is not None else {}


def _config_dict(cfg) -> dict:
    if hasattr(cfg, "to_dict"):
        return plain(cfg.to_dict())
    if is_dataclass(cfg):
        return plain(asdict(cfg))
    return plain(cfg)


def resolve_path(path_or_name) -> Path:
    """A path to a file, or a bare name meaning scenarios/<name>.yaml at the repo root."""
    p = Path(path_or_name)
    if p.suffix in (".yaml", ".yml") or p.is_file() or len(p.parts) > 1:
        return p
    return SCENARIO_DIR / f"{p.name}.yaml"


def load_scenario(path_or_name, overrides=()) -> Scenario:
    """Read, override and validate a scenario file (see the module docstring)."""
    path = resolve_path(path_or_name)
    known = ", ".join(sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))) or "none"
    data, _ = read_yaml_file(path, f"an existing scenario file (named scenarios: {known})")
    return scenario_from_dict(data, where=str(path), overrides=overrides)


def scenario_from_dict(data, *, where: str = "<scenario>", overrides=()) -> Scenario:
    data = copy.deepcopy(data)
    if not isinstance(data, dict):
        raise ConfigError(where, "<top level>", "a mapping of scenario fields", _type_name(data))
    sets = [parse_override(o) for o in overrides]
    for key, value, text in sets:
        apply_override(data, key, value, where=f"{where} (--set {text})")
    try:
        return _validate(data, where)
    except ConfigError as exc:
        # name the --set that caused it, when one did
        field = exc.field.replace("[", ".").replace("]", "")
        for key, _, text in sets:
            if field == key or field.startswith(key + ".") or key.startswith(field + "."):
                raise ConfigError(f"{where} (--set {text})", exc.field, exc.expected) from None
        raise


def parse_override(text: str):
    """'a.b.c=value' -> ('a.b.c', value parsed as a YAML scalar, text)."""
    if not isinstance(text, str) or "=" not in text or not text.split("=", 1)[0].strip():
        raise ConfigError("--set", str(text), "key=value with a dotted key, "
                                              "e.g. noise.sigma_scale=2")
    key, raw = (s.strip() for s in text.split("=", 1))
    try:
        # a number with leading zeros is a name (KITTI sequence 0012), not YAML 1.1's octal 10
        value = raw if re.fullmatch(r"0\d+", raw) else safe_load(raw) if raw else None
    except yaml.YAMLError:
        raise ConfigError("--set", key, "a YAML value (number, true/false, string, [list])",
                          raw) from None
    return key.replace("[", ".").replace("]", ""), value, text


def apply_override(data: dict, key: str, value, *, where: str) -> None:
    """Set data[a][b][c] = value for key 'a.b.c' (list items by index, 'actors.0.speed')."""
    parts = key.split(".")
    node = data
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        dotted = ".".join(parts[:i + 1])
        if isinstance(node, list):
            if not part.lstrip("-").isdigit() or not -len(node) <= int(part) < len(node):
                raise ConfigError(where, dotted, f"a list index in 0..{len(node) - 1}", part)
            idx = int(part)
            if last:
                node[idx] = value
            else:
                node = node[idx]
        elif isinstance(node, dict):
            if last:
                node[part] = value
            else:
                if node.get(part) is None:
                    node[part] = {}
                node = node[part]
        else:
            raise ConfigError(where, ".".join(parts[:i]), "a mapping or list to set a field in",
                              node)


def _validate(data: dict, where: str) -> Scenario:
    f = Fields(data, where, "", _TOP_KEYS)
    name = f.string("name")
    dt = f.number("dt", 0.1, gt=0, hi=10.0)
    if "duration" not in f.d:
        raise f.error("duration", "a value (required field is missing)")
    duration = f.number("duration", None, gt=0, hi=MAX_DURATION)   # null = the source's length
    n_frames = None if duration is None else int(round(duration / dt))
    if n_frames is not None and n_frames < 1:
        raise f.error("duration", f"at least one frame (duration >= dt = {dt} s)", duration)
    if n_frames is not None and n_frames > MAX_FRAMES:
        raise f.error("duration", f"at most {MAX_FRAMES:,} frames (duration / dt; got "
                      f"{n_frames:,} with dt = {dt} s)", duration)
    seed = f.number("seed", 0, lo=0, hi=MAX_SEED, integer=True)
    source = f.mapping("source")
    source_name = Fields({"name": source.get("name")}, where, "source", ("name",)).string("name")
    if source_name not in SOURCES:
        raise ConfigError(where, "source.name", f"one of {sorted(SOURCES)}", source_name)
    if n_frames is None and source_name not in OWN_LENGTH:
        raise f.error("duration", f"a number of seconds > 0 (null, the source's own length, is "
                                  f"only for {', '.join(sorted(OWN_LENGTH))})")
    settings = {k: v for k, v in source.items() if k != "name"}
    # the factory validates its own settings (cheap: simulators start only in frames())
    src = get_source_factory(source_name)(copy.deepcopy(settings), where=where, seed=seed, dt=dt,
                                          n_frames=n_frames)
    if n_frames is None:
        n_frames, duration = src.native_frames, round(src.native_frames * dt, 9)
        if n_frames < 1:
            raise f.error("duration", "a number of seconds: the source has no frames of its own")
        if n_frames > MAX_FRAMES:
            raise f.error("duration", f"a source of at most {MAX_FRAMES:,} frames (got "
                          f"{n_frames:,})", duration)
    occluders = _occluders(f)
    sensor, noise = _sensor_and_noise(f, where, src)
    _check_false_boxes_per_run(noise, n_frames, where)
    tracker_name, preset_name, tracker_set, tracker_config = _tracker(f, where)
    if "dt" not in tracker_set:   # the filter's Δt is the scenario's frame interval
        tracker_config = tracker_config.replace(dt=dt)
    return Scenario(name=name, description=f.string("description", "").strip(), where=where,
                    seed=seed, duration=duration, dt=dt, n_frames=n_frames,
                    source_name=source_name, source_settings=settings, occluders=occluders,
                    sensor=sensor, noise=noise, tracker_name=tracker_name,
                    tracker_preset=preset_name, tracker_set=tracker_set,
                    tracker_config=tracker_config, raw=data)


def _occluders(f: Fields) -> tuple[Occluder, ...]:
    out = []
    for i, item in enumerate(f.items("occluders", [])):
        g = Fields(item, f.where, f"occluders[{i}]", ("kind", "polygon"))
        poly = g.points("polygon", min_len=3)
        x, y = poly[:, 0], poly[:, 1]
        if abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) < 1e-9:
            raise g.error("polygon", "a polygon with non-zero area")
        out.append(Occluder(kind=g.string("kind", "building", OCCLUDER_KINDS), polygon=poly))
    return tuple(out)


def _check_false_boxes_per_run(noise, n_frames: int, where: str) -> None:
    """The false boxes the noise fields ask for over the whole run, against what a run holds
    (sim.sensor.config.MAX_FALSE_PER_RUN); a frame's bound is NoiseConfig's own."""
    # imported where used, as the sensor below: start-up time (sim.sensor loads numba and
    # scipy, ~2 s, which a command that reads no scenario does not pay)
    # imported here, not at the top: start-up (loads numba, scipy)
    from sim.sensor.config import MAX_FALSE_PER_RUN, false_boxes_per_frame

    for name, per_frame in false_boxes_per_frame(noise).items():
        if per_frame * n_frames > MAX_FALSE_PER_RUN:
            raise ConfigError(where, f"noise.{name}", f"at most {MAX_FALSE_PER_RUN:,} false "
                              f"boxes a run (sim.sensor.config.MAX_FALSE_PER_RUN); "
                              f"{per_frame:,.0f} a frame x {n_frames:,} frames are "
                              f"{per_frame * n_frames:,.0f}", getattr(noise, name))


def _sensor_and_noise(f: Fields, where: str, source=None):
    # imported where used: start-up time, as in _check_false_boxes_per_run
    # imported here, not at the top: start-up (loads numba, scipy)
    from sim.sensor import noise_from_dict, sensor_from_dict

    sensor_d = f.mapping("sensor", {})
    noise_d = f.mapping("noise", {})
    return sensor_from_dict(sensor_d, where, source), noise_from_dict(noise_d, where)


def _tracker(f: Fields, where: str):
    """(name, preset, set, TrackerConfig). A built-in tracker's `set` holds TrackerConfig fields
    on top of the preset (or preset file); any other tracker's `set` is its own settings, the
    factory's keyword arguments, checked against its signature (sim.trackers.protocol)."""
    g = f.sub("tracker", _TRACKER_KEYS, default={})
    name = g.string("name", "robmot")
    try:
        e = entry(name)
    except UserError as exc:
        raise g.error("name", f"a tracker that loads ({exc})", name) from None
    changes = g.mapping("set", {})
    base = None
    if g.has("config"):
        # a preset file: its preset and set are the base, this file's set goes on top
        pf = _preset_file(g, where)
        if g.has("preset") and g.string("preset") != pf.preset:
            raise g.error("preset", f"no preset, or the config file's ({pf.preset!r})",
                          g.raw("preset"))
        preset_name, base = pf.preset, pf.config
    else:
        preset_name = g.string("preset", "casa", tuple(PRESETS))
    if not e.robmot_config:   # a plugin: its own settings; the preset is RobMOT's, unused
        for k, v in changes.items():
            if isinstance(v, (dict, list)) or (isinstance(v, float) and not np.isfinite(v)):
                raise ConfigError(where, f"tracker.set.{k}", "a finite YAML scalar "
                                  "(number, string, true/false or null)", v)
        check_settings(name, e.factory, changes, where)
        return name, preset_name, dict(changes), tracker_config(preset_name, {}, where, base=base)
    return name, preset_name, dict(changes), tracker_config(preset_name, changes, where,
                                                            base=base)


def _preset_file(g: Fields, where: str):
    value = g.string("config")
    base_dir = Path(where).parent if not where.startswith("<") else None
    try:
        return read_preset_file(resolve_config_path(value, base_dir))
    except ConfigError as exc:
        raise g.error("config", f"a valid preset file ({exc})", value) from None
