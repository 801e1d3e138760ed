"""The checks `robmot regress` (sim/cli/regress.py) makes before a suite runs, as a library:
a tracker's fixed settings (`check_tracker_settings`) and the baseline file `--update` may
write (`update_target`: the tracker's own file or the one given, never into an installed
package, never another tracker's without `force`). Bad input is one UserError naming the flag.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

from sim.base import paths
from sim.base.errors import UserError
from sim.regress import baseline_tracker, display_path, own_baseline
from sim.trackers import uses_robmot_config


def check_tracker_settings(tracker: str, settings: dict[str, Any]) -> None:
    """--tracker-set is for a tracker of its own kind: RobMOT's kind takes its settings from
    each suite case's scenario."""
    if settings and uses_robmot_config(tracker):
        raise UserError(f"--tracker-set: tracker {tracker!r} takes RobMOT's settings from "
                        "each suite case's scenario (a case's set: tracker.set.FIELD=VALUE)")


def update_target(tracker: str, baseline: str | Path | None = None,
                  force: bool = False) -> tuple[str | Path, str | None]:
    """(the baseline file --update writes, the tracker its file now holds or None): `baseline`,
    or the tracker's own scenarios/regress/baseline-<tracker>.json (refused from an installed
    wheel, whose shipped baselines are read-only); a file holding another tracker's baseline is
    refused unless `force`, before anything runs."""
    if baseline is None and paths.INSTALLED:   # nothing is written into the install
        raise UserError(f"--update: the shipped baselines ({own_baseline(tracker)}) "
                        "are part of the installed package; write yours elsewhere with "
                        "--baseline FILE")
    target = baseline if baseline is not None else own_baseline(tracker)
    holder = baseline_tracker(target)
    if holder is not None and holder != tracker and not force:
        # refused before anything runs: never silently another tracker's baseline
        own = display_path(own_baseline(tracker))
        where = (f"--baseline {display_path(target)}" if baseline is not None
                 else display_path(target))
        hint = (f", or omit --baseline to write {own}" if baseline is not None
                and own != display_path(target) else "")
        raise UserError(f"{where}: holds the baseline of tracker {holder!r}, not "
                        f"{tracker!r}; not replaced (add --force to replace it{hint})")
    return target, holder
