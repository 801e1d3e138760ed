"""`robmot tune`'s options as a library (sim/cli/tune.py holds the parser and its help):
`TuneOptions` holds them as given, text as on the command line; `.request()` is the checked
TuneRequest the search runs (sim.tune.driver.tune), `.command()` the canonical command line a
preset file records. A Python user writes

    tune(TuneOptions(out="tuned/casa.yaml", detections="data/kitti/detections/casa",
                     preset="casa", budget=50).request())
"""
from __future__ import annotations

import shlex
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sim.base.errors import UserError
from sim.trackers import uses_robmot_config
from sim.trackers.choice import check_tracker, parse_tracker_set
from sim.trackers.overrides import parse_sets
from sim.tune.driver import TuneRequest, check_request
from sim.tune.space import parse_ranges


@dataclass(frozen=True)
class TuneOptions:
    """The options of `robmot tune`, each named as its flag (--tracker-set: tracker_set)."""

    out: str
    detections: str | None = None
    labels: str | None = None
    calib: str | None = None
    poses: str | None = None
    split: str = "train-minus-val"
    scenarios: str | None = None            # "A,B"
    study: str | None = None
    seeds: int = 3
    profile: str | None = None
    tracker: str | None = None
    tracker_set: tuple[str, ...] = ()       # KEY=VALUE each
    preset: str | None = None
    config: str | None = None
    set: tuple[str, ...] = ()               # FIELD=VALUE each
    fields: str | None = None               # "A,B"
    range: tuple[str, ...] = ()             # FIELD=LO:HI each
    objective: str = "HOTA"
    budget: int = 200
    seed: int = 0
    executor: str = "local"
    address: str | None = None
    workers: int | None = None

    def request(self) -> TuneRequest:
        """The options as a TuneRequest (checked for what needs no data)."""
        fields = None
        if self.fields is not None:
            fields = tuple(f.strip() for f in self.fields.split(",") if f.strip())
            if not fields:
                raise UserError("empty search space: --fields names no field")
        tracker, tracker_set = self.plugin()
        req = TuneRequest(
            out=Path(self.out), preset=self.preset, config_file=_path(self.config),
            sets=parse_sets(self.set), fields=fields, ranges=parse_ranges(self.range),
            objective=self.objective, budget=self.budget, seed=self.seed,
            detections=_path(self.detections), labels=_path(self.labels),
            calib=_path(self.calib), poses=_path(self.poses), split=self.split,
            scenarios=(tuple(s.strip() for s in self.scenarios.split(",") if s.strip())
                       if self.scenarios is not None else None),
            study=_path(self.study), seeds=self.seeds, profile=self.profile,
            executor=self.executor, address=self.address, workers=self.workers,
            command=self.command(), tracker=tracker, tracker_set=tracker_set)
        check_request(req)
        return req

    def plugin(self) -> tuple[str | None, dict[str, Any]]:
        """(tracker, fixed settings) for --tracker: None for RobMOT (the default)."""
        if self.tracker is None or self.tracker == "robmot":
            if self.tracker_set:
                raise UserError("--tracker-set: RobMOT's settings are --set FIELD=VALUE here")
            return None, {}
        check_tracker(self.tracker)
        if uses_robmot_config(self.tracker):
            raise UserError(f"--tracker {self.tracker}: robmot tune searches RobMOT's "
                            "thresholds (the default) or your own tracker's settings; for a "
                            "variant give its switches with --set")
        return self.tracker, parse_tracker_set(self.tracker_set)

    def command(self) -> str:
        """The command line, canonical (options in a fixed order, defaults left out)."""
        parts = ["robmot", "tune"]
        for opt in ("detections", "labels", "calib", "poses", "scenarios", "study", "profile",
                    "tracker", "preset", "config"):
            if getattr(self, opt) is not None:
                parts += [f"--{opt}", str(getattr(self, opt))]
        for s in self.tracker_set:
            parts += ["--tracker-set", s]
        if self.split != "train-minus-val" and self.detections is not None:
            parts += ["--split", self.split]
        if self.scenarios is not None and self.seeds != 3:
            parts += ["--seeds", str(self.seeds)]
        for s in self.set:
            parts += ["--set", s]
        if self.fields is not None:
            parts += ["--fields", self.fields]
        for r in self.range:
            parts += ["--range", r]
        for opt, default in (("objective", "HOTA"), ("budget", 200), ("seed", 0)):
            if getattr(self, opt) != default:
                parts += [f"--{opt}", str(getattr(self, opt))]
        if self.workers is not None:
            parts += ["--workers", str(self.workers)]
        parts += ["--out", str(self.out)]
        return shlex.join(parts)


def _path(value: str | None) -> Path | None:
    return Path(value) if value is not None else None
