"""sim/experiments/sim_to_real_setup.py: the detectors and the command line of `robmot
sim-to-real`, called as a library (the command's own tests run it through the CLI)."""
from __future__ import annotations

import pytest

from sim.base.errors import UserError
from sim.experiments.sim_to_real_setup import command_line, detectors


def test_the_four_vendored_detectors_by_default_and_own_ones_with_presets(tmp_path):
    assert [d.name for d in detectors(None)] == ["casa", "pointrcnn", "pvrcnn", "second"]
    (tmp_path / "dets").mkdir()
    got = detectors(None, [f"mine={tmp_path / 'dets'}", "second"], ["pvrcnn", "second=casa"])
    assert [(d.name, d.preset, d.vendored) for d in got] == \
        [("second", "casa", True), ("mine", "pvrcnn", False)]
    assert got[1].detections == str(tmp_path / "dets") and got[1].profile is None
    assert got[0].profile.endswith("second.yaml")


@pytest.mark.parametrize("kw, flag", [
    ({"vendored": ","}, "--detectors"),
    ({"vendored": None, "own": ["casa=somewhere"]}, "--detector casa=somewhere"),
    ({"vendored": "casa", "presets": ["second=casa"]}, "--preset second=..."),
    ({"vendored": "casa", "presets": ["casa=nope"]}, "--preset casa=nope"),
    ({"vendored": "casa", "profiles": ["casa=missing.yaml"]}, "missing.yaml: --profile casa"),
])
def test_bad_input_names_the_flag(kw, flag):
    with pytest.raises(UserError, match=flag.replace(".", r"\.")):
        detectors(**kw)


def test_the_command_line_leaves_defaults_out():
    assert command_line() == "robmot sim-to-real"
    assert command_line(vendored="casa,second", sequences="0012", seeds=2, in_sample=False,
                        effects=False, presets=["casa=pvrcnn"]) == (
        "robmot sim-to-real --detectors casa,second --preset casa=pvrcnn --sequences 0012 "
        "--seeds 2 --no-in-sample --no-effects")
