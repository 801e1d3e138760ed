"""The choice of a tracker as the commands take it (`--tracker`, `--tracker-set`, and RobMOT's
--preset/--config, switches and --set; sim/cli/tracker_args.py holds the options and their
help), as a library: `check_tracker` (the tracker loads), `parse_tracker_set` (its settings,
KEY=VALUE with VALUE a YAML scalar), `robmot_config` (RobMOT's configuration: preset or preset
file, variant, switches, then --set fields) and `other_tracker` (another tracker's settings,
checked against its factory). Bad input is one UserError naming the flag.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import yaml

from robmot.config import PRESETS, VARIANTS, TrackerConfig, preset
from sim.base.errors import ConfigError, UserError
from sim.trackers import entry
from sim.trackers.overrides import parse_sets
from sim.trackers.preset_file import read_preset_file
from sim.trackers.protocol import check_settings, factory_parameters


def check_tracker(name: str | None, flag: str = "--tracker") -> None:
    """One line naming the flag when the tracker does not load (sim.trackers.entry says why)."""
    if name is None:
        return

    try:
        entry(name)
    except UserError as exc:
        raise UserError(f"{flag} {name}: {exc}") from None


def parse_tracker_set(items: Iterable[str] | None) -> dict[str, Any]:
    """'KEY=VALUE' strings -> {key: YAML scalar}, one line naming the bad item."""
    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key or not key.replace("_", "a").isalnum() or key[0].isdigit():
            raise UserError(f"--tracker-set {item!r}: expected KEY=VALUE with KEY a setting "
                            "name (letters, digits, _)")
        try:
            value = yaml.safe_load(raw) if raw.strip() else None
        except yaml.YAMLError:
            raise UserError(f"--tracker-set {key}: expected a YAML scalar, got {raw!r}") from None
        if isinstance(value, (dict, list)) or (isinstance(value, float)
                                               and not math.isfinite(value)):
            raise UserError(f"--tracker-set {key}: expected a finite scalar (number, string, "
                            f"true/false or null), got {raw!r}")
        if key in out:
            raise UserError(f"--tracker-set {key}: given twice")
        out[key] = value
    return out


def robmot_config(preset_name: str | None, config_file: str | None, variant: str | None = None,
                  *, no_dt: bool = False, no_validity: bool = False,
                  report_coasting: bool = False, association: str | None = None,
                  validity_score: str | None = None, output: str | None = None,
                  report_box: str | None = None, sets: Sequence[str] = ()) -> TrackerConfig:
    """preset (or preset file) -> variant -> switches -> `sets` (FIELD=VALUE), a validated
    TrackerConfig (`robmot track`'s --preset/--config, --tracker, the switch flags, --set)."""
    if (preset_name is None) == (config_file is None):
        raise UserError("give one of --preset NAME or --config FILE.yaml")
    if preset_name is not None and preset_name not in PRESETS:
        raise UserError(f"unknown preset {preset_name!r}; known: {', '.join(PRESETS)}")
    changes = dict(VARIANTS.get(variant or "", {}))
    if no_dt:
        changes["use_dt_noise"] = False
    if no_validity:
        changes["use_validity"] = False
    if report_coasting:
        changes["report_coasting"] = True
    for name, value in (("association", association), ("validity_score", validity_score),
                        ("output", output), ("report_box", report_box)):
        if value is not None:
            changes[name] = value
    changes.update(parse_sets(sets))
    try:
        if config_file is not None:
            return read_preset_file(config_file).config.replace(**changes)
        return preset(preset_name, **changes)
    except (TypeError, ValueError) as exc:
        raise UserError(f"tracker configuration: {exc}") from None


def other_tracker(name: str, settings: dict[str, Any], preset_name: str | None = None,
                  robmot_options: Sequence[tuple[str, str]] = (),
                  ) -> tuple[str, dict[str, Any], dict[str, Any]]:
    """(name, settings, context) of a tracker of its own kind on KITTI (10 Hz): its settings
    checked against its factory, `preset_name` passed on when the factory takes a preset.
    `robmot_options`: (attribute, flag) of the RobMOT options given, each refused (the first
    named) unless it is the preset such a factory takes."""
    factory = entry(name).factory
    takes = factory_parameters(factory)[0]
    context: dict[str, Any] = {"dt": 0.1}                          # KITTI: 10 Hz
    if "preset" in takes and preset_name:   # its own per-detector config
        context["preset"] = preset_name
    given = [flag for attr, flag in robmot_options
             if not (attr == "preset" and "preset" in takes)]
    if given:
        raise UserError(f"{given[0]}: a RobMOT option; tracker {name!r} takes its own settings "
                        "with --tracker-set KEY=VALUE")

    try:
        check_settings(name, factory, settings, "--tracker-set", prefix="--tracker-set")
    except ConfigError as exc:
        raise UserError(f"--tracker-set {exc.field.split('.', 1)[-1]}: expected "
                        f"{exc.expected}") from None
    return name, settings, context
