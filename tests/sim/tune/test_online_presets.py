"""The tuned online presets (robmot.config.PRESETS['<det>-online']) are the preset files
`robmot tune` wrote into reports/online_tuning/presets/, and the paper's stay as printed."""
from __future__ import annotations

from dataclasses import fields
from pathlib import Path

import pytest

from robmot.config import PRESETS, preset
from sim.trackers.preset_file import read_preset_file

REPO = Path(__file__).parents[3]
DETECTORS = ("casa", "pointrcnn", "pvrcnn", "second")


@pytest.mark.parametrize("det", DETECTORS)
def test_named_online_preset_is_the_tuned_file(det):
    pf = read_preset_file(REPO / "reports" / "online_tuning" / "presets" / f"{det}-online.yaml")
    named = preset(f"{det}-online")
    assert pf.preset == det and pf.tuned["data"]["split"] == "train-minus-val"
    assert named.output == "online"
    # every field but the baseline threshold, which a named preset ties to its own α_nconf
    for f in fields(named):
        if f.name != "baseline_score_threshold":
            assert getattr(named, f.name) == getattr(pf.config, f.name), f.name


def test_the_papers_presets_are_unchanged():
    assert PRESETS["casa"] == dict(sigma=3.0, alpha_legit=25.0, alpha_nconf=0.0, alpha_conf=0.0,
                                   dt_var_x=0.034966, dt_var_y=0.019720)
    assert PRESETS["second"]["alpha_legit"] == 10.0 and PRESETS["second"]["alpha_conf"] == -2.0
