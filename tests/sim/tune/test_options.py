"""sim/tune/options.py: `robmot tune`'s options called as a library."""
from __future__ import annotations

from pathlib import Path

import pytest

from sim.base.errors import UserError
from sim.tune.options import TuneOptions


def test_options_give_the_request_and_the_canonical_command():
    opts = TuneOptions(out="tuned/x y.yaml", scenarios="parked_drift, dense_traffic", seeds=4,
                       preset="second", set=("output=online",), range=("sigma=1:3",),
                       budget=20)
    req = opts.request()
    assert req.out == Path("tuned/x y.yaml") and req.scenarios == ("parked_drift",
                                                                  "dense_traffic")
    assert req.sets == {"output": "online"} and req.ranges == {"sigma": (1.0, 3.0)}
    assert req.command == opts.command() == (
        "robmot tune --scenarios 'parked_drift, dense_traffic' --preset second --seeds 4 "
        "--set output=online --range sigma=1:3 --budget 20 --out 'tuned/x y.yaml'")
    assert not req.plugin and req.kind == "simulated"


@pytest.mark.parametrize("kw, message", [
    ({"fields": ","}, "empty search space"),
    ({"tracker_set": ("a=1",)}, "--tracker-set: RobMOT's settings are --set"),
    ({"tracker": "robmot-code"}, "--tracker robmot-code: robmot tune searches"),
])
def test_bad_options_are_one_line_naming_the_flag(kw, message):
    with pytest.raises(UserError, match=message):
        TuneOptions(out="o.yaml", scenarios="parked_drift", preset="casa", **kw).request()
