"""What one trial of `robmot tune` costs, on real labelled data or on simulated scenarios.

A *task* is what the driver prepares once and sends to every worker (picklable, no paths a
remote machine would lack); ``task.make(scratch)`` builds the worker's *objective*, a callable
``values -> record`` kept for the worker's lifetime:

- ``KittiTask``: the tuning split's detection, label, calibration (and pose) files as bytes.
  The objective writes them once into its scratch folder, parses the detections once and
  prepares one ``KittiEvaluation``; a trial tracks every sequence with
  ``base.replace(**values)`` exactly as ``robmot track`` does and scores the tracks as
  ``robmot eval --no-by-range`` does (TrackEval Kitti2DBox, Car).
- ``SimTask``: a small study (scenarios × seeds, tracker robmot, a detector profile). A trial
  runs every run of it with the values as ``tracker.set.<field>`` overrides; the record holds
  the mean of each metric over the runs (sums for counts such as ghost frames).

A record: {"value": the objective, "HOTA", "MOTA", ..., "latency" (confirmation latency, frames),
"fp" (real: FP boxes of the evaluation; simulated: ghost frames reported), "seconds"}; its rates
and the value (every objective is a rate) in percent, as every score the testbed shows.
"""
from __future__ import annotations

import shutil
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from sim.base.errors import UserError
from sim.io import vendored
from sim.io.files import read_yaml_file
from sim.io.kitti import companion, load_sequence, read_sequence, sequence_files, sequence_name
from sim.kitti.splits import label_sequences, resolve_split
from sim.kitti.track import step_boxes, track_boxes, write_rows
from sim.metrics.units import in_percent
from sim.trackers import make_tracker

OBJECTIVES = ("HOTA", "MOTA", "IDF1", "DetA", "AssA")      # all: higher is better
_KITTI_KEEP = ("HOTA", "DetA", "AssA", "MOTA", "IDF1", "IDSW", "FP", "FN", "TP")
_SIM_MEAN = ("HOTA", "DetA", "AssA", "MOTA", "IDF1", "confirm_latency_frames")
_SIM_SUM = ("IDSW", "FP", "FN", "ghost_tracks_confirmed", "ghost_frames_reported")


def check_objective(name: str) -> str:
    if name not in OBJECTIVES:
        raise UserError(f"--objective {name}: expected one of {', '.join(OBJECTIVES)}")
    return name


# ----------------------------------------------------------------------------------------
# real data

@dataclass(frozen=True, eq=False)
class KittiTask:
    base: object                  # robmot.TrackerConfig: the start (preset + --set)
    objective: str
    sequences: tuple[str, ...]
    detections: dict              # sequence -> (file name, bytes)
    labels: dict
    eval_calib: dict              # calibration the evaluation uses (range distances)
    calib: dict | None = None     # calibration the tracker uses (None: camera axes)
    poses: dict | None = None
    tracker: tuple | None = None  # (name, fixed settings) of another tracker than RobMOT

    def make(self, scratch: Path | None = None) -> KittiObjective:
        return KittiObjective(self, scratch)


def kitti_task(detections, labels, calib, poses, split: str, base, objective: str,
               tracker=None):
    """Read the tuning split's files: (task, its detection scores, notes worth printing).

    UserError when the folders are missing or empty, when the split's sequences and the
    detections have none in common, or when a detection file has no score column."""
    labels = Path(labels) if labels is not None else vendored.LABELS
    label_files = label_sequences(labels)
    split_seqs = resolve_split(split, list(label_files), str(labels))
    det_files = {sequence_name(p): p for p in sequence_files(detections, "detections")}
    common = tuple(s for s in split_seqs if s in det_files)
    if not common:
        raise UserError(f"labels {labels} (split {split}: {', '.join(split_seqs)}) and "
                        f"detections {detections} ({', '.join(det_files)}) have no sequence "
                        "in common")
    notes = []
    missing = [s for s in split_seqs if s not in det_files]
    if missing:
        notes.append(f"note: no detections for split sequence(s) {', '.join(missing)}: tuning "
                     f"on the other {len(common)}")
    scores = []
    for s in common:
        seq = read_sequence(det_files[s])
        if len(seq) and not seq.has_score:
            raise UserError(f"{det_files[s]}: detections need a score column")
        scores.append(seq.score)

    def files(folder, what):
        if folder is None:
            return None
        if not Path(folder).is_dir():
            raise UserError(f"{folder}: {what} folder not found")
        return {s: _named(companion(folder, det_files[s], what)) for s in common}

    eval_calib = Path(calib) if calib is not None else vendored.CALIB
    task = KittiTask(base=base, objective=objective, sequences=common,
                     detections={s: _named(det_files[s]) for s in common},
                     labels={s: _named(label_files[s]) for s in common},
                     eval_calib=files(eval_calib, "calibration"),
                     calib=files(calib, "calibration"), poses=files(poses, "pose"),
                     tracker=tracker)
    return task, np.concatenate(scores), notes


def _named(path: Path) -> tuple[str, bytes]:
    return path.name, path.read_bytes()


class KittiObjective:
    """One worker's state: parsed detections and one KittiEvaluation, reused by every trial."""

    def __init__(self, task: KittiTask, scratch: Path | None = None):
        # imported here, not at the top: start-up (loads numba, scipy)
        from sim.kitti.evaluate import KittiEvaluation

        self.task = task
        root = Path(tempfile.mkdtemp(prefix="robmot-tune-", dir=scratch))
        self.root = root
        folders = {}
        for what, files in (("det", task.detections), ("labels", task.labels),
                            ("eval_calib", task.eval_calib), ("calib", task.calib),
                            ("poses", task.poses)):
            if files is None:
                folders[what] = None
                continue
            folders[what] = root / what
            folders[what].mkdir()
            for name, data in files.values():
                (folders[what] / name).write_bytes(data)
        self.loaded = [(s, load_sequence(folders["det"] / task.detections[s][0],
                                         folders["calib"], folders["poses"]))
                       for s in task.sequences]
        self.evaluation = KittiEvaluation(folders["labels"], ",".join(task.sequences),
                                          folders["eval_calib"])
        self.tracks = root / "tracks"

    def close(self) -> None:
        self.evaluation.close()
        shutil.rmtree(self.root, ignore_errors=True)

    def __call__(self, values: dict) -> dict:
        t0 = time.perf_counter()
        plugin = self.task.tracker
        config = self.task.base.replace(**values) if plugin is None else None
        self.tracks.mkdir(exist_ok=True)
        for s, (seq, boxes, calib) in self.loaded:
            if plugin is None:
                rows, bbox2d = track_boxes(boxes, seq.n_frames, config)
            else:
                name, fixed = plugin
                settings = {**fixed, **values}
                rows, bbox2d = step_boxes(boxes, seq.n_frames, lambda name=name, settings=settings:
                    make_tracker(name, settings=settings, context={"dt": 0.1}))
            write_rows(self.tracks / f"{s}.txt", rows, bbox2d, calib, boxes.ego_pose)
        c = self.evaluation.evaluate(self.tracks, by_range=False).combined
        rec = {k: _plain(c.summary[k]) for k in _KITTI_KEEP}
        rec["latency"] = c.measures["confirm_latency_frames"]
        rec["never_reported"] = c.measures["label_tracks_never_reported"]
        rec["fp"] = rec["FP"]
        rec = in_percent(rec)
        rec["value"] = rec[self.task.objective]
        rec["seconds"] = round(time.perf_counter() - t0, 3)
        return rec


# ----------------------------------------------------------------------------------------
# simulated data

@dataclass(frozen=True, eq=False)
class SimTask:
    study: object                 # sim.study.spec.Study: runs with the fixed tracker settings
    base: object                  # robmot.TrackerConfig the space's start values come from
    objective: str

    def make(self, scratch: Path | None = None) -> SimObjective:
        return SimObjective(self)


def sim_task(base_overrides: dict, base, objective: str, scenarios=None, study_file=None,
             seeds: int = 3, tracker: str = "robmot"):
    """The small study a simulated trial runs: scenarios (names or files) or a study file,
    tracker robmot, `base_overrides` (dotted keys: tracker.preset, noise.profile,
    tracker.set.<field>) applied to every run. (task, detection scores of its first run)."""
    # imported here, not at the top: start-up (loads yaml, tqdm)
    from sim.study.spec import build_scenario, study_from_dict

    if study_file is not None:
        data, _ = read_yaml_file(study_file, "an existing study file")
        if not isinstance(data, dict):
            raise UserError(f"{study_file}: expected a study mapping")
        data = dict(data)
        clash = sorted(k for k in (data.get("set") or {}) if k in base_overrides
                       or k.startswith("tracker.set."))
        if clash:
            raise UserError(f"{study_file}: set.{clash[0]} is decided by robmot tune "
                            "(--preset, --profile, --set, the searched fields)")
        data["set"] = {**(data.get("set") or {}), **base_overrides}
        base_dir = Path(study_file).parent
    else:
        data = {"name": "tune", "scenarios": list(scenarios), "seeds": {"count": int(seeds)},
                "set": dict(base_overrides)}
        base_dir = None
    data["trackers"] = [tracker]
    study = study_from_dict(data, where=str(study_file or "--scenarios"), base_dir=base_dir)
    first = study.runs[0]
    from sim.run.runner import run_scenario  # start-up: loads yaml

    result = run_scenario(build_scenario(study.scenario_files[first.scenario_key], first))
    scores = np.concatenate([f.detections.score for f in result.sensor])
    return SimTask(study=study, base=base, objective=objective), scores


class SimObjective:
    def __init__(self, task: SimTask):
        # imported here, not at the top: start-up (loads yaml, tqdm)
        from sim.study.executors import Context

        self.task = task
        self.ctx = Context(scenario_files=task.study.scenario_files)

    def close(self) -> None:
        pass

    def __call__(self, values: dict) -> dict:
        # imported here, not at the top: start-up (loads yaml, tqdm)
        from sim.study.executors import execute_run

        t0 = time.perf_counter()
        extra = tuple((f"tracker.set.{k}", v) for k, v in values.items())
        runs = [execute_run(replace(r, params=tuple(r.params) + extra), self.ctx)["metrics"]
                for r in self.task.study.runs]
        rec = {}
        for k in _SIM_MEAN:
            vals = [m[k] for m in runs if m.get(k) is not None]
            rec[k] = float(np.mean(vals)) if vals else None
        for k in _SIM_SUM:
            rec[k] = int(sum(m.get(k) or 0 for m in runs))
        rec["latency"] = rec["confirm_latency_frames"]
        rec["fp"] = rec["ghost_frames_reported"]
        rec["runs"] = len(runs)
        rec = in_percent(rec)
        rec["value"] = rec[self.task.objective]
        rec["seconds"] = round(time.perf_counter() - t0, 3)
        return rec


def _plain(v):
    return v.item() if isinstance(v, np.generic) else v
