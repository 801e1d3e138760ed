"""Preset files: one tracker configuration in YAML, as `robmot tune` writes them.

    # tuned by: robmot tune --detections ... --preset casa --set output=online --out casa.yaml
    preset: casa                # the base: a named preset (robmot.config.PRESETS)
    set:                        # TrackerConfig fields changed from the base
      output: online
      alpha_legit: 3.1
    tuned:                      # optional: what `robmot tune` recorded (objective, value,
      objective: HOTA           # split, sequences, detections, labels, budget, seed, space,
      value: 79.14              # date, robmot_version); never read back into the config;
      units: {rates: percent}   # value, start_value and metrics' rates in percent
    description: free text      # optional

A ``tuned:`` block without ``units`` was written before the objective was stored in percent (its
value a fraction); ``read_preset_file`` gives it in percent (``sim.metrics.units.read_tuned``).

The configuration is ``robmot.preset(preset).replace(**set)``. Every command that takes a
tracker reads it: ``robmot track --config FILE``, ``robmot run --config FILE``, a scenario's
``tracker.config: FILE`` (a relative path is relative to the scenario file's folder) and a
study's ``set: {tracker.config: FILE}`` (applied to each scenario, so the same rule holds). A
wrong file is one ConfigError naming the file and the field.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import yaml

from robmot.config import PRESETS
from sim.base.fields import Fields
from sim.io.files import plain, read_yaml_file, write_atomic
from sim.trackers.overrides import tracker_config

TOP_KEYS = ("preset", "set", "tuned", "description")


@dataclass(frozen=True)
class PresetFile:
    where: str                   # the file (for messages)
    preset: str                  # base preset name
    set: dict[str, Any]          # field -> value on top of the base
    config: object               # robmot.TrackerConfig, validated
    tuned: dict[str, Any] | None = None    # robmot tune's record, if any
    description: str = ""


def read_preset_file(path: str | Path) -> PresetFile:
    """Read and validate a preset file (see the module docstring)."""
    where = str(path)
    data, _ = read_yaml_file(path, "an existing preset file (YAML with preset: and set:)")
    f = Fields(data, where, "", TOP_KEYS)
    name = cast(str, f.string("preset", choices=tuple(PRESETS)))   # required: never None
    changes = dict(f.mapping("set", {}))
    tuned = None
    if f.has("tuned"):
        from sim.metrics.units import read_tuned  # start-up: sim.metrics loads numba

        tuned = read_tuned(dict(f.mapping("tuned")), where)
    config = tracker_config(name, changes, where, prefix="set")
    return PresetFile(where=where, preset=name, set=changes, config=config, tuned=tuned,
                      description=cast(str, f.string("description", "")).strip())


def resolve_config_path(value: str | Path, base_dir: Path | None) -> Path:
    """A preset file path as written in a scenario: relative to the scenario's folder."""
    p = Path(value).expanduser()
    if not p.is_absolute() and base_dir is not None:
        p = base_dir / p
    return p


def write_preset_file(path: str | Path, preset: str, changes: dict[str, Any],
                      tuned: dict[str, Any] | None = None,
                      header: str = "", description: str = "") -> Path:
    """Write a preset file atomically; reading it back gives preset(preset).replace(**changes)."""
    doc: dict[str, Any] = {"preset": preset, "set": plain(dict(changes))}
    if description:
        doc["description"] = description
    if tuned is not None:
        doc["tuned"] = plain(tuned)
    lines = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines())
    text = lines + yaml.safe_dump(doc, sort_keys=False, width=100, default_flow_style=None,
                                  allow_unicode=True)
    path = Path(path)
    write_atomic(path, text)
    return path

