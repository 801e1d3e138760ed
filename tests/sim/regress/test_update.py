"""sim/regress/update.py: the checks before `robmot regress` runs, called as a library."""
from __future__ import annotations

import pytest

from sim.base import paths
from sim.base.errors import UserError
from sim.regress.update import check_tracker_settings, update_target

ROBMOTS = paths.REGRESS_DIR / "baseline-robmot.json"


def test_another_trackers_baseline_is_refused_unless_forced():
    with pytest.raises(UserError, match=r"holds the baseline of tracker 'robmot', not "
                                        r"'robmot-no-dt'; not replaced \(add --force"):
        update_target("robmot-no-dt", ROBMOTS)
    assert update_target("robmot-no-dt", ROBMOTS, force=True) == (ROBMOTS, "robmot")
    assert update_target("robmot") == (ROBMOTS, "robmot")      # its own file, by default


def test_an_installed_package_is_never_written(monkeypatch):
    monkeypatch.setattr(paths, "INSTALLED", True)
    with pytest.raises(UserError, match="--baseline FILE"):
        update_target("robmot")


def test_robmots_kind_takes_no_tracker_set():
    check_tracker_settings("ab3dmot", {"max_age": 2})
    check_tracker_settings("robmot", {})
    with pytest.raises(UserError, match="^--tracker-set: tracker 'robmot-no-dt' takes"):
        check_tracker_settings("robmot-no-dt", {"sigma": 2})
