"""One `robmot tune`: request -> task and space -> search -> preset file (+ its figure).

    req = TuneRequest(out=Path("casa-online.yaml"), preset="casa", sets={"output": "online"},
                      detections=Path("data/kitti/detections/casa"), budget=200)
    result = tune(req, progress=print_trial)

The preset file holds ``preset:`` (the base), ``set:`` (the --config file's set, the --set
fields, then the chosen values) and ``tuned:`` (objective and its value on the tuning data,
the start's value, both in percent as its ``units`` says, the data, budget, seed, fixed
fields, space, date, version, and the command, whose --workers the trials depend on). Paths
are written as given, or relative to the current folder when they lie inside it.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

from sim.base.errors import UserError
from sim.metrics.units import UNITS
from sim.tune.plots import FIGURE_WRITER, search_figure

FP_LABEL = {"kitti": "FP boxes (evaluation)", "simulated": "ghost frames reported"}


@dataclass(frozen=True)
class TuneRequest:
    out: Path                              # the preset file to write (FILE.yaml)
    preset: str | None = None              # base: a named preset ...
    config_file: Path | None = None        # ... or a preset file
    sets: dict = field(default_factory=dict)      # fixed TrackerConfig fields (--set)
    fields: tuple | None = None            # searched fields (None: every active threshold)
    ranges: dict = field(default_factory=dict)    # field -> (low, high)
    objective: str = "HOTA"
    budget: int = 200
    seed: int = 0
    # real data (robmot eval on the tuning split) ...
    detections: Path | None = None
    labels: Path | None = None             # None: the vendored KITTI training labels
    calib: Path | None = None
    poses: Path | None = None
    split: str = "train-minus-val"
    # ... or simulated (a small study with a detector profile)
    scenarios: tuple | None = None
    study: Path | None = None
    seeds: int = 3
    profile: str | None = None
    # where trials run
    executor: str = "local"
    address: str | None = None
    workers: int | None = None
    command: str = ""                      # as invoked (recorded in the preset file)
    figure: bool = True                    # also write FILE.png
    # another tracker than RobMOT (the tracker protocol): its name and fixed settings; the
    # search is over its own settings (its factory's search_space, --range) and FILE.yaml a
    # settings file (tracker, set, tuned) instead of a preset file
    tracker: str | None = None
    tracker_set: dict = field(default_factory=dict)

    @property
    def plugin(self) -> bool:
        return self.tracker is not None

    @property
    def kind(self) -> str:
        return "kitti" if self.detections is not None else "simulated"


@dataclass(frozen=True)
class TuneResult:
    outcome: object                        # sim.tune.search.SearchOutcome
    space: object
    preset_file: Path
    figure: Path | None
    db: Path
    data: dict                             # what it was tuned on (as in the preset file)
    notes: tuple = ()


def check_request(req: TuneRequest) -> None:
    """The checks that need no data: one UserError each."""
    # imported here, not at the top: start-up (loads numpy)
    from sim.tune.objective import check_objective

    if req.budget < 1:
        raise UserError(f"--budget {req.budget}: expected at least 1 trial")
    check_objective(req.objective)
    if req.plugin:
        given = [f for f, v in (("--preset", req.preset), ("--config", req.config_file),
                                ("--set", req.sets)) if v]
        if given:
            raise UserError(f"{given[0]}: a RobMOT option; tracker {req.tracker!r} takes its "
                            "own settings (--tracker-set KEY=VALUE fixes one)")
    elif (req.preset is None) == (req.config_file is None):
        raise UserError("give one of --preset NAME or --config FILE.yaml")
    real, sim = req.detections is not None, bool(req.scenarios) or req.study is not None
    if real == sim:
        raise UserError("tune on real data (--detections DIR [--labels DIR]) or on simulated "
                        "data (--scenarios A,B or --study FILE), one of the two")
    if req.scenarios is not None and req.study is not None:
        raise UserError("give --scenarios or --study, not both")
    if real and (req.profile is not None):
        raise UserError("--profile is for simulated data (--scenarios/--study)")
    if req.seeds < 1:
        raise UserError(f"--seeds {req.seeds}: expected at least 1")
    if req.workers is not None and req.workers < 1:
        raise UserError(f"--workers {req.workers}: expected at least 1")
    if not 0 <= req.seed < 2**32:      # the sampler's seed (numpy's SeedSequence entropy)
        raise UserError(f"--seed {req.seed}: expected an integer from 0 to {2**32 - 1:,}")
    if Path(req.out).suffix not in (".yaml", ".yml"):
        raise UserError(f"--out {req.out}: expected a .yaml file (the preset file to write)")
    check_outputs(req)


def figure_path(out) -> Path:
    """The figure beside the preset file: FILE.png for FILE.yaml."""
    return Path(out).with_suffix(".png")


def check_outputs(req: TuneRequest) -> None:
    """Before any work: --out is not an input (--config, --study), and the figure written
    beside it (FILE.png) replaces only a figure robmot tune drew (its PNG text says so), never
    a user's file of that name."""
    # imported here, not at the top: start-up (loads numpy)
    from sim.io.files import png_writer
    from sim.io.outdir import check_distinct

    check_distinct({"--out": req.out}, {"--config": req.config_file, "--study": req.study})
    if not req.figure:
        return
    fig = figure_path(req.out)
    check_distinct({"--out": req.out, "its figure": fig},
                   {"--config": req.config_file, "--study": req.study})
    if (fig.exists() or fig.is_symlink()) and (
            fig.is_symlink() or not fig.is_file() or png_writer(fig) != FIGURE_WRITER):
        raise UserError(f"{fig}: robmot tune --out {req.out} writes its figure here, and this "
                        f"{'file' if fig.is_file() else 'entry'} is not a figure robmot tune "
                        "drew; move it away or choose another --out")


def tune(req: TuneRequest, progress=None) -> TuneResult:
    # imported here, not at the top: start-up (loads yaml, tqdm, numpy)
    from sim.tune.search import SearchSpec, db_path, run_search
    from sim.tune.space import ScoreStats, build_space
    from sim.tune.workers import make_pool

    check_request(req)
    base, preset_name, file_set = _base(req)
    if not req.plugin:       # the ranges' bounds need no data: checked before any is read
        from sim.tune.space import check_ranges  # start-up: loads numpy

        check_ranges(base, req.ranges)
    if req.plugin:       # its space needs no data: checked before any is read
        # start-up: loads numpy
        from sim.trackers import entry
        from sim.tune.space import plugin_space

        space, start = plugin_space(req.tracker, entry(req.tracker).factory, req.fields,
                                    req.ranges, req.tracker_set)
    if req.kind == "kitti":
        task, scores, data, notes = _kitti(req, base)
    else:
        task, scores, data, notes = _simulated(req, base, preset_name)
    if not req.plugin:
        space = build_space(base, req.fields, ScoreStats.of(scores), req.ranges, req.sets)
        start = {f: getattr(base, f) for f in space.fields}
    settings = {"preset": preset_name, "base_set": _plain(file_set), "fixed": _plain(req.sets),
                "data": {k: v for k, v in data.items() if k in ("kind", "split", "sequences",
                                                                  "digest", "scenarios",
                                                                  "seeds", "profile")}}
    if req.plugin:     # a search of another tracker is its own (a resume checks these too)
        settings.update(tracker=req.tracker, tracker_set=_plain(req.tracker_set))
    spec = SearchSpec(space, start, req.objective, req.budget, req.seed, settings)
    db = db_path(req.out)
    outcome = run_search(spec, lambda: make_pool(req.executor, task, req.workers, req.address),
                         db, progress)
    path = _write(req, preset_name, file_set, outcome, space, data)
    fig = None
    if req.figure:
        fig = search_figure(figure_path(req.out), outcome.trials, space,
                            req.objective, FP_LABEL[req.kind],
                            f"robmot tune: {req.objective} on {_data_line(data)}, "
                            f"{len(outcome.trials)} trials")
    return TuneResult(outcome, space, path, fig, db, data, tuple(notes))


# ----------------------------------------------------------------------------------------
def _base(req: TuneRequest):
    """(start TrackerConfig, base preset name, the config file's set); (None, None, {}) for
    another tracker than RobMOT."""
    # imported here, not at the top: start-up (loads numpy)
    from robmot.config import PRESETS, preset

    if req.plugin:
        return None, None, {}
    try:
        if req.config_file is not None:
            from sim.trackers.preset_file import read_preset_file  # start-up: loads numpy, yaml

            pf = read_preset_file(req.config_file)
            return pf.config.replace(**req.sets), pf.preset, dict(pf.set)
        if req.preset not in PRESETS:
            raise UserError(f"unknown preset {req.preset!r}; known: {', '.join(PRESETS)}")
        return preset(req.preset, **req.sets), req.preset, {}
    except (TypeError, ValueError) as exc:
        raise UserError(f"tracker configuration: {exc}") from None


def _kitti(req: TuneRequest, base):
    # imported here, not at the top: start-up (loads numpy)
    from sim.tune.objective import kitti_task

    task, scores, notes = kitti_task(req.detections, req.labels, req.calib, req.poses,
                                     req.split, base, req.objective,
                                     tracker=(req.tracker, dict(req.tracker_set))
                                     if req.plugin else None)
    digest = hashlib.sha256()
    for s in task.sequences:
        for files in (task.detections, task.labels, task.calib or {}, task.poses or {}):
            if s in files:
                digest.update(files[s][0].encode() + b"\0" + files[s][1])
    from sim.io import vendored  # start-up: loads numpy

    data = {"kind": "kitti", "split": req.split, "sequences": list(task.sequences),
            "detections": _shown(req.detections),
            "labels": _shown(req.labels if req.labels is not None else vendored.LABELS),
            "calib": _shown(req.calib) if req.calib is not None else None,
            "poses": _shown(req.poses) if req.poses is not None else None,
            "digest": digest.hexdigest()[:16]}
    return task, scores, data, notes


def _simulated(req: TuneRequest, base, preset_name: str):
    # imported here, not at the top: start-up (loads numba, scipy, numpy)
    from sim.sensor import PROFILES
    from sim.tune.objective import sim_task

    profile = req.profile or (None if preset_name is None else next(
        (p for p in (preset_name, preset_name.split("-")[0]) if p in PROFILES), None))
    if profile not in PROFILES:
        raise UserError(f"--profile {profile or '(none)'}: expected a detector profile, one of "
                        f"{', '.join(PROFILES)}")
    overrides = {"noise.profile": profile}
    if req.plugin:
        overrides.update({f"tracker.set.{k}": v for k, v in req.tracker_set.items()})
    elif req.config_file is not None:
        overrides.update({"tracker.config": str(Path(req.config_file).resolve()),
                          "tracker.preset": None})
    else:
        overrides["tracker.preset"] = preset_name
    overrides.update({f"tracker.set.{k}": v for k, v in req.sets.items()})
    task, scores = sim_task(overrides, base, req.objective, scenarios=req.scenarios,
                            study_file=req.study, seeds=req.seeds,
                            tracker=req.tracker or "robmot")
    runs = task.study.runs
    data = {"kind": "simulated", "profile": profile,
            "scenarios": sorted({r.scenario for r in runs}),
            "seeds": sorted({r.seed for r in runs}), "runs": len(runs),
            "study": _shown(req.study) if req.study is not None else None,
            "digest": hashlib.sha256(" ".join(r.run_id for r in runs).encode()).hexdigest()[:16]}
    return task, scores, data, []


def _write(req: TuneRequest, preset_name: str, file_set: dict, outcome, space, data) -> Path:
    # imported here, not at the top: start-up (loads yaml, numpy)
    from sim.trackers.preset_file import write_preset_file

    best = outcome.best
    changes = {**file_set, **req.sets, **best.values}
    if req.plugin:
        changes = {**req.tracker_set, **best.values}
    rec = best.record
    tuned = {
        "objective": req.objective, "value": round(best.value, 6),
        "start_value": round(outcome.start.value, 6) if outcome.start else None,
        "units": dict(UNITS),          # value, start_value and the metrics' rates: percent
        "best_trial": best.number, "trials": len(outcome.trials), "budget": req.budget,
        "seed": req.seed,
        "data": {k: v for k, v in data.items() if v is not None},
        "fixed": dict(req.tracker_set if req.plugin else req.sets), "space": space.to_dict(),
        "metrics": {k: (round(v, 6) if isinstance(v, float) else v) for k, v in rec.items()
                    if k not in ("value", "seconds")},
        # when the search last completed a trial (a rerun with nothing to do keeps it)
        "date": max(t.completed for t in outcome.trials)[:10] or None,
        "robmot_version": _version(),
        "command": req.command or None,
    }
    header = (f"Tuned by robmot tune: {req.objective} {best.value:.2f} on "
              f"{_data_line(data)} (start {outcome.start.value:.2f})"
              if outcome.start else f"Tuned by robmot tune: {req.objective} "
              f"{best.value:.2f} on {_data_line(data)}")
    if req.command:
        header += f"\nTo redo: {req.command}"
    if req.plugin:
        return _write_settings(req.out, req.tracker, changes, tuned, header)
    return write_preset_file(req.out, preset_name, changes, tuned, header=header)


def tracker_set_flags(changes: dict) -> str:
    """The chosen settings as the --tracker-set flags that reproduce them."""
    import shlex  # start-up: loads shlex

    return " ".join(f"--tracker-set {shlex.quote(f'{k}={v}')}" for k, v in changes.items())


def _write_settings(path, tracker: str, changes: dict, tuned: dict, header: str) -> Path:
    """Another tracker's tuned settings: {tracker, set, tuned}, written atomically (the
    commands take them as --tracker NAME with the --tracker-set flags in the header)."""
    import yaml  # optional: yaml (the testbed extra)

    # imported here, not at the top: start-up (loads numpy)
    from sim.io.files import write_atomic

    head = "".join(f"# {line}\n" for line in header.splitlines())
    head += f"# Use: --tracker {tracker} {tracker_set_flags(changes)}\n"
    body = yaml.safe_dump({"tracker": tracker, "set": _plain(changes), "tuned": _plain(tuned)},
                          sort_keys=False, width=100)
    write_atomic(Path(path), head + body)
    return Path(path)


def _data_line(data: dict) -> str:
    if data["kind"] == "kitti":
        return f"{data['split']} ({len(data['sequences'])} sequences of {data['detections']})"
    return (f"{', '.join(data['scenarios'])} × {len(data['seeds'])} seeds, profile "
            f"{data['profile']} (simulated)")


def _shown(path) -> str:
    """A path as given, relative to the current folder when it lies inside it."""
    p = Path(path)
    try:
        return str(p.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def _version() -> str | None:
    from importlib import metadata  # start-up: loads importlib.metadata

    try:
        return metadata.version("robmot-testbed")
    except metadata.PackageNotFoundError:
        return None


def _plain(d: dict) -> dict:
    # imported here, not at the top: start-up (loads numpy)
    from sim.io.files import plain

    return plain(dict(d))
