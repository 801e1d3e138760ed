"""pytest plugin: assert tracker metrics on testbed scenarios in your own test suite.

    # conftest.py (at your test suite's root)
    pytest_plugins = ["sim.pytest_plugin"]

    # test_my_tracker.py
    from sim.pytest_plugin import assert_metrics

    def test_survives_occlusion(testbed):
        s = testbed.run("prolonged_occlusion", tracker=MyTracker, seed=0, duration=20)
        assert_metrics(s, MOTA=(">=", 50), IDSW=("<=", 10), drift_mean_m=("<", 1.0))

    def test_no_regression(testbed):
        report = testbed.regress(tracker="robmot")    # the committed suite and baseline
        assert report.passed, report.table()

`tracker` is a tracker name ("robmot", "robmot-no-dt", ..., "package.module:factory", or one
you registered with sim.trackers.register_tracker), a class or factory called with its
settings as keyword arguments, `tracker_set={...}` (a new tracker per run; the tracker
protocol: docs/trackers.md), or a tracker object with step (one run). Keyword overrides are
the scenario's fields, `__` for a dot:
`noise__ghost_birth_rate=0.5` is `--set noise.ghost_birth_rate=0.5`; `overrides=[...]` takes
`key=value` strings as `robmot run --set` does. Same scenario + seed ⇒ the same numbers.
"""
from __future__ import annotations

import json
import math
import operator

import pytest

_OPS = {">=": operator.ge, ">": operator.gt, "<=": operator.le, "<": operator.lt,
        "==": operator.eq, "!=": operator.ne}


class Testbed:
    """What the `testbed` fixture gives a test."""

    __test__ = False  # not a test class, whatever its name

    def result(self, scenario, tracker="robmot", seed: int = 0, *, overrides=(),
               tracker_set=None, **fields):
        """The whole sim.run.runner.RunResult (truth, sensor frames, tracks, metrics)."""
        # imported here, not at the top: start-up (loads yaml, numpy)
        from sim.regress.suite import tracker_for
        from sim.run.runner import run_scenario
        from sim.run.scenario import load_scenario

        sets = [f"seed={int(seed)}", *overrides,
                *(f"{k.replace('__', '.')}={json.dumps(v)}" for k, v in fields.items())]
        scen = load_scenario(scenario, sets)
        return run_scenario(scen, tracker=tracker_for(tracker, scen), tracker_set=tracker_set)

    def run(self, scenario, tracker="robmot", seed: int = 0, *, overrides=(), tracker_set=None,
            **fields) -> dict:
        """Simulate, track and score one scenario; the metrics summary (metrics.json 'summary':
        HOTA, MOTA, IDF1, IDSW, FP, FN, drift_mean_m, reid_rate, ghost_tracks_confirmed, ...;
        rates in percent, as metrics.json has them: sim.metrics.units)."""
        from sim.metrics.units import for_output  # start-up: loads numpy, scipy, numba, yaml

        return for_output(self.result(scenario, tracker, seed, overrides=overrides,
                                      tracker_set=tracker_set, **fields).metrics)["summary"]

    def regress(self, tracker="robmot", *, suite=None, baseline=None, cases=(), workers: int = 1,
                tracker_set=None):
        """The regression suite against a baseline (defaults: the committed ones);
        a sim.regress.Report with .passed, .failed and .table()."""
        # imported here, not at the top: start-up (loads yaml, numpy)
        from sim.regress import regress

        return regress(tracker, suite=suite, baseline=baseline, cases=cases, workers=workers,
                       tracker_set=tracker_set)


def assert_metrics(summary: dict, **checks) -> None:
    """assert_metrics(s, MOTA=(">=", 50), IDSW=("<=", 3)): one AssertionError listing every
    check that fails (an undefined metric, None, fails any check)."""
    bad = []
    for name, check in checks.items():
        if not (isinstance(check, tuple) and len(check) == 2 and check[0] in _OPS):
            raise TypeError(f"assert_metrics: {name}= expected (op, value) with op one of "
                            f"{list(_OPS)}, got {check!r}")
        op, want = check
        if name not in summary:
            bad.append(f"{name}: not in the summary (known: {', '.join(sorted(summary))})")
            continue
        got = summary[name]
        if got is None or (isinstance(got, float) and math.isnan(got)):
            bad.append(f"{name} is undefined (no samples), expected {op} {want}")
        elif not _OPS[op](got, want):
            bad.append(f"{name} = {got:.6g}, expected {op} {want}")
    if bad:
        raise AssertionError("metrics check failed: " + "; ".join(bad))


@pytest.fixture
def testbed() -> Testbed:
    """Run testbed scenarios from a test: testbed.run(name, tracker=..., seed=..., **fields)."""
    return Testbed()
