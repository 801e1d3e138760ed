"""sim/trackers/choice.py called as a library (the commands' tests run it through the CLI)."""
from __future__ import annotations

import pytest

from robmot.config import VARIANTS, preset
from sim.base.errors import UserError
from sim.trackers.choice import other_tracker, parse_tracker_set, robmot_config


def test_robmot_config_is_preset_then_variant_then_switches_then_sets():
    got = robmot_config("casa", None, "robmot-code", no_validity=True, output="online",
                        sets=["sigma=2.5"])
    assert got == preset("casa", **{**VARIANTS["robmot-code"], "use_validity": False,
                                     "output": "online", "sigma": 2.5})
    with pytest.raises(UserError, match="give one of --preset NAME or --config"):
        robmot_config(None, None)
    with pytest.raises(UserError, match="unknown preset 'nope'"):
        robmot_config("nope", None)


def test_another_tracker_refuses_robmot_options_and_checks_its_settings():
    assert other_tracker("nearest", {}) == ("nearest", {}, {"dt": 0.1})
    with pytest.raises(UserError, match="^--no-dt: a RobMOT option; tracker 'nearest'"):
        other_tracker("nearest", {}, robmot_options=[("no_dt", "--no-dt")])
    with pytest.raises(UserError, match="^--tracker-set no_such_setting"):
        other_tracker("nearest", {"no_such_setting": 1})


def test_tracker_settings_are_yaml_scalars():
    assert parse_tracker_set(["gate=2", "name=greedy", "on=true", "x="]) == \
        {"gate": 2, "name": "greedy", "on": True, "x": None}
    with pytest.raises(UserError, match="--tracker-set gate: given twice"):
        parse_tracker_set(["gate=1", "gate=2"])
