"""`robmot track` as a library: KITTI detection files in, KITTI tracking results out.

What `robmot track` (sim/cli/track.py, its options and messages) runs, and what the tuner,
the reproductions and the peers' report call: what is written (Writing, build_writing:
a tracker's defaults, tracker_writing, then the options given), RobMOT's compiled sequence call
(track_boxes), any other tracker stepped frame by frame on the protocol's KittiFrame
(step_boxes), the written rows (written_rows, bounded_rows, write_rows) and a whole folder
(track_folder). The command's --help describes every option.
"""
from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from robmot import track_sequence
from robmot.config import VARIANTS
from robmot.sequence import TrackRows
from robmot.types import Detections
from sim.base.errors import UserError
from sim.io.camera import image_boxes, image_boxes_cam, in_lidar_range
from sim.io.kitti import (
    load_sequence,
    poses_for,
    rows_in_bounds,
    sequence_files,
    sequence_name,
    world_to_lidar,
    write_tracking,
)
from sim.io.outdir import TRACKS, check_target, staged
from sim.trackers import entry, make_tracker, uses_robmot_config

if TYPE_CHECKING:
    from robmot.config import TrackerConfig
    from robmot.sequence import TrackRows
    from sim.io.kitti import Calib, KittiSequence, LidarBoxes


@dataclass(frozen=True)
class Writing:
    """What `robmot track` writes and which box point it tracks: input/output choices, not
    the tracker's (see the module docstring)."""

    box2d: str = "detection"        # "detection" | "projected"
    output_rule: str = "all"        # "all" | "code"
    point: str = "centre"           # "centre" | "bottom"
    last_frame: str = "write"       # "write" | "skip": the rows of a file's last frame

    def __post_init__(self) -> None:
        for name, choices in (("box2d", ("detection", "projected")),
                              ("output_rule", ("all", "code")), ("point", ("centre", "bottom")),
                              ("last_frame", ("write", "skip"))):
            if getattr(self, name) not in choices:
                raise ValueError(f"Writing.{name}: expected one of {list(choices)}, "
                                 f"got {getattr(self, name)!r}")

    @property
    def needs_p2(self) -> bool:
        return self.box2d == "projected" or self.output_rule == "code"


def build_writing(args: Any) -> Writing:
    """The tracker's writing defaults (tracker_writing), then the explicit --box2d /
    --output-rule / --track-point / --last-frame."""
    base = tracker_writing(getattr(args, "tracker", None) or "robmot")
    return Writing(box2d=getattr(args, "box2d", None) or base.box2d,
                   output_rule=getattr(args, "output_rule", None) or base.output_rule,
                   point=getattr(args, "track_point", None) or base.point,
                   last_frame=getattr(args, "last_frame", None) or base.last_frame)


def tracker_writing(name: str) -> Writing:
    """Writing() with the defaults a tracker's factory declares as `factory.writing`
    ({Writing field: value}: robmot-code's are the authors' C++'s, sim.trackers.VARIANT_WRITING;
    castrack skips a file's last frame)."""
    declared = getattr(entry(name).factory, "writing", None)
    if not declared:
        return Writing()
    known = {f.name for f in fields(Writing)}
    bad = sorted(set(declared) - known) if isinstance(declared, dict) else ["(not a dict)"]
    if bad:
        raise UserError(f"tracker {name!r}: its factory's `writing` names {bad[0]!r}; expected "
                        f"a dict of {', '.join(sorted(known))}")
    try:
        return Writing(**declared)
    except ValueError as exc:
        raise UserError(f"tracker {name!r}: its factory's `writing`: {exc}") from None


_factory_writing = tracker_writing      # its older name
# what the authors' C++ writes (robmot-code's writing); every other variant writes as Writing()
CODE_WRITING = tracker_writing("robmot-code")


# ----------------------------------------------------------------------------------------
def track_boxes(boxes: LidarBoxes, n_frames: int,
                config: TrackerConfig) -> tuple[TrackRows, np.ndarray]:
    """A fresh tracker over frames 0..n_frames-1 of one sequence's LidarBoxes: the reported
    rows (robmot.TrackRows) and their 2D boxes (the matched detection's, -1 when coasting)."""
    rows = track_sequence(boxes.frame, boxes.xyz, boxes.lwh, boxes.yaw, boxes.score, config,
                          n_frames=n_frames, ego_pose=boxes.ego_pose)
    rows = rows.take(rows.reported)
    bbox2d = np.full((len(rows), 4), -1.0)
    det = rows.det_index >= 0
    bbox2d[det] = boxes.bbox2d[rows.det_index[det]]
    return rows, bbox2d


class KittiFrame:
    """The protocol's frame on KITTI files: `detections` (LiDAR frame), `frame`, `bbox2d`
    (the detections' own 2D boxes, as read), no truth (`truth_id` -1, `origin` -1); for a
    tracker that works on KITTI's own coordinates, `kitti` ({column: (M,) or (M, k) array} of
    the detection rows as read, camera coordinates: alpha, bbox2d, hwl, xyz_cam (the bottom
    centre), rotation_y, score, type) and `calib` (sim.io.kitti Calib, or None)."""

    __slots__ = ("detections", "frame", "bbox2d", "truth_id", "origin", "kitti", "calib")

    def __init__(self, detections: Any, frame: int, bbox2d: np.ndarray,
                 kitti: dict[str, np.ndarray] | None = None, calib: Calib | None = None) -> None:
        self.detections, self.frame, self.bbox2d = detections, frame, bbox2d
        self.truth_id = np.full(len(detections), -1, np.int64)
        self.origin = np.full(len(detections), -1, np.int8)
        self.kitti, self.calib = kitti, calib


_KITTI_COLUMNS = ("alpha", "bbox2d", "hwl", "xyz_cam", "rotation_y", "score", "type")


def step_boxes(boxes: LidarBoxes, n_frames: int, make: Callable[[], Any],
               seq: KittiSequence | None = None,
               calib: Calib | None = None) -> tuple[TrackRows, np.ndarray]:
    """A fresh tracker (`make()`) stepped over frames 0..n_frames-1 of one sequence, as `robmot
    run` steps it; its reported rows as robmot.TrackRows (det_index into the sequence's rows)
    and their 2D boxes: the tracker's own (make_tracks(bbox2d=...)) where it gives them, else
    the matched detection's, -1 when coasting. `seq` (the KittiSequence the boxes came from)
    and `calib` reach the tracker as frame.kitti and frame.calib."""
    trk = make()
    order = np.argsort(boxes.frame, kind="stable")        # input order within a frame
    cut = np.searchsorted(boxes.frame[order], np.arange(n_frames + 1))
    history: list[Any]
    rows_of: list[np.ndarray]
    history, rows_of = [], []
    for t in range(n_frames):
        sel = order[cut[t]:cut[t + 1]]
        det = Detections(boxes.xyz[sel], boxes.lwh[sel], boxes.yaw[sel], boxes.score[sel])
        pose = None if boxes.ego_pose is None else boxes.ego_pose[t]
        raw = None if seq is None else {k: getattr(seq, k)[sel] for k in _KITTI_COLUMNS}
        history.append(trk.step(KittiFrame(det, t, boxes.bbox2d[sel], raw, calib), pose))
        rows_of.append(sel)
    fin = getattr(trk, "finalize", None)
    history = fin(history) if fin is not None else history
    parts: list[dict[str, np.ndarray]]
    own2d: list[np.ndarray]
    parts, own2d = [], []
    for t, (tr, sel) in enumerate(zip(history, rows_of, strict=False)):
        r = np.flatnonzero(np.asarray(tr.reported, bool))
        own = tr.__dict__.get("_bbox2d")           # the tracker's own 2D boxes, if it gives them
        own2d.append(np.full((r.size, 4), np.nan) if own is None else np.asarray(own, float)[r])
        di = np.asarray(tr.det_index, np.int64)[r]
        parts.append(dict(frame=np.full(r.size, t, np.int64), ids=np.asarray(tr.ids, np.int64)[r],
                          xyz=np.asarray(tr.xyz, float)[r], lwh=np.asarray(tr.lwh, float)[r],
                          yaw=np.asarray(tr.yaw, float)[r],
                          certainty=np.nan_to_num(np.asarray(tr.certainty, float)[r]),
                          det_index=np.where(di >= 0, sel[np.maximum(di, 0)] if sel.size else -1,
                                             -1),
                          confirmed=np.asarray(tr.confirmed, bool)[r],
                          matched=np.asarray(tr.matched, bool)[r],
                          reported=np.ones(r.size, bool)))
    cat: dict[str, Any] = {k: (np.concatenate([p[k] for p in parts]) if parts else
               np.zeros((0, 3) if k in ("xyz", "lwh") else 0)) for k in
           ("frame", "ids", "xyz", "lwh", "yaw", "certainty", "det_index", "confirmed",
            "matched", "reported")}
    for k in ("frame", "ids", "det_index"):
        cat[k] = cat[k].astype(np.int64)
    for k in ("confirmed", "matched", "reported"):
        cat[k] = cat[k].astype(bool)
    rows = TrackRows(**cat)
    bbox2d = np.full((len(rows), 4), -1.0)
    matched = rows.det_index >= 0
    bbox2d[matched] = boxes.bbox2d[rows.det_index[matched]]
    if own2d:
        mine = np.concatenate(own2d)
        given = ~np.isnan(mine).any(axis=1)
        bbox2d[given] = mine[given]
    return rows, bbox2d


def written_rows(rows: TrackRows, bbox2d: np.ndarray, seq: KittiSequence, boxes: LidarBoxes,
                 calib: Any, config: TrackerConfig,   # calib: a Calib with P2 when needs_p2
                 writing: Writing) -> tuple[TrackRows, np.ndarray]:
    """The rows `writing` keeps and their 2D boxes (see the module docstring).

    The projected box is the reported 3D box. Where that is the detection's own box
    (report_box="detection", a matched row), the detection's camera box is projected as read,
    in the C++'s float precision (sim.io.camera), so the pixels are the C++'s."""
    if not writing.needs_p2 or len(rows) == 0:
        return rows, bbox2d
    xyz, yaw = rows.xyz, rows.yaw
    if boxes.ego_pose is not None:
        xyz, yaw = world_to_lidar(xyz, yaw, poses_for(boxes.ego_pose, rows.frame, seq.path))
    report_box = "filtered" if config is None else config.report_box   # None: another tracker
    own = rows.det_index >= 0 if report_box == "detection" else np.zeros(len(rows), bool)
    box, touches = np.empty((len(rows), 4)), np.empty(len(rows), dtype=bool)
    if own.any():
        d = rows.det_index[own]
        exact = image_boxes_cam(seq.xyz_cam[d], seq.hwl[d], seq.rotation_y[d], calib.P2,
                                float32=True)
        box[own], touches[own] = exact.box, exact.touches
    if not own.all():
        rest = ~own
        proj = image_boxes(xyz[rest], rows.lwh[rest], yaw[rest], calib, point=writing.point)
        box[rest], touches[rest] = proj.box, proj.touches
    if writing.box2d == "projected":
        bbox2d = box
    if writing.output_rule == "code":
        keep = in_lidar_range(xyz) & touches
        rows, bbox2d = rows.take(keep), bbox2d[keep]
    return rows, bbox2d


def bounded_rows(rows: TrackRows, bbox2d: np.ndarray, calib: Calib | None,
                 poses: np.ndarray | None, point: str = "centre",
                 path: str | Path = "<tracks>") -> tuple[TrackRows, np.ndarray, int]:
    """(rows, bbox2d, tracks ended): a track whose box leaves the KITTI file bounds
    (|value| <= 1e7, sim.io.kitti.rows_in_bounds; a coasting prediction of a fast object does
    on legal input) ends there: its rows from the first one outside on are not written. The
    rows inside are written as always; the count is reported (Summary.left_bounds)."""

    if not len(rows):
        return rows, bbox2d, 0
    ok = rows_in_bounds(rows.frame, rows.xyz, rows.lwh, rows.yaw, rows.certainty, bbox2d,
                        calib, poses, point, path)
    if ok.all():
        return rows, bbox2d, 0
    ids, first = np.unique(rows.ids[~ok], return_index=True)
    first_frame = rows.frame[~ok][first]            # rows are in frame order
    cut = np.full(len(rows), np.iinfo(np.int64).max)
    at = np.searchsorted(ids, rows.ids)
    hit = (at < len(ids)) & (ids[np.minimum(at, len(ids) - 1)] == rows.ids)
    cut[hit] = first_frame[at[hit]]
    keep = rows.frame < cut
    return rows.take(keep), bbox2d[keep], int(ids.size)


def write_rows(path: str | Path, rows: TrackRows, bbox2d: np.ndarray, calib: Calib | None,
               poses: np.ndarray | None, point: str = "centre") -> None:
    """The rows in the KITTI tracking layout; the score column is the certainty score f_t."""
    write_tracking(path, rows.frame, rows.ids, "Car", rows.xyz, rows.lwh, rows.yaw,
                   score=rows.certainty, bbox2d=bbox2d, calib=calib, poses=poses,
                   truncated=0, occluded=0, point=point)


def _VARIANTS() -> Any:
    return VARIANTS


def _maker(tracker: tuple[str, Any, Any], config: TrackerConfig) -> Callable[[], Any]:
    name, settings, context = tracker
    if uses_robmot_config(name):
        return lambda: make_tracker(name, config)
    return lambda: make_tracker(name, settings=settings, context=context)


@dataclass
class Summary:
    sequences: int = 0
    frames: int = 0
    boxes: int = 0
    tracks: int = 0
    rows: int = 0
    seconds: float = 0.0
    parse_s: float = 0.0
    track_s: float = 0.0
    write_s: float = 0.0
    left_bounds: int = 0      # tracks ended where their box left the KITTI bounds (bounded_rows)

    @property
    def fps(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else float("inf")

    def line(self) -> str:
        return (
            f"tracked {self.sequences} sequences, {self.frames} frames, {self.boxes} boxes: "
            f"{self.tracks} tracks, {self.rows} rows written in {self.seconds:.2f} s "
            f"({self.fps:,.0f} frames/s; parse {self.parse_s:.2f} s, track {self.track_s:.2f} s, "
            f"write {self.write_s:.2f} s)"
            + (
                f"; {self.left_bounds} track(s) ended where their box left the KITTI file "
                "bounds (|value| <= 1e7)"
                if self.left_bounds
                else ""
            )
        )


def track_folder(det_dir: str | Path, out_dir: str | Path, config: TrackerConfig,
                 calib_dir: str | Path | None = None, pose_dir: str | Path | None = None,
                 writing: Writing = Writing(), sequences: Iterable[str] | None = None,
                 tracker: tuple[str, Any, Any] | None = None) -> Summary:
    """Parse and check every sequence (or only those named in `sequences`), then track and
    write each; returns the counts. `tracker`: None, RobMOT with `config` (one compiled call a
    sequence); or (name, settings, context) of any other tracker (sim.trackers), stepped frame
    by frame (a built-in of RobMOT's kind, e.g. nearest, gets `config`)."""
    t0 = time.perf_counter()
    files = sequence_files(det_dir, "detections")
    if sequences is not None:
        files = [f for f in files if sequence_name(f) in set(sequences)]
    for folder, what in ((calib_dir, "calibration"), (pose_dir, "pose")):
        if folder is not None and not Path(folder).is_dir():
            raise UserError(f"{folder}: {what} folder not found")
    out = Path(out_dir)
    if out.exists() and out.resolve() == Path(det_dir).resolve():
        raise UserError(f"{out}: output folder must differ from the detections folder")
    check_target(out, TRACKS, "OUT_DIR")     # a user's folder is refused before any work
    loaded = [load_sequence(f, calib_dir, pose_dir, writing.point) for f in files]
    for f, (seq, _, calib) in zip(files, loaded, strict=False):
        if len(seq) and not seq.has_score:
            raise UserError(f"{f}: detections need a score column (got {seq.layout} layout "
                            "without score)")
        if len(seq) and writing.needs_p2 and (calib is None or calib.P2 is None):
            opts = [o for o, on in (("--box2d projected", writing.box2d == "projected"),
                                    ("--output-rule code", writing.output_rule == "code")) if on]
            raise UserError(f"{f}: {' and '.join(opts)} {'need' if len(opts) > 1 else 'needs'} "
                            "P2 to project boxes into the image: pass --calib DIR with "
                            "calib/NNNN.txt holding a P2: line (--tracker robmot-code implies "
                            "both; --box2d detection --output-rule all turn them off)")
        if len(seq) and writing.needs_p2:
            uses = [o for o, on in (("--box2d projected", writing.box2d == "projected"),
                                    ("--output-rule code", writing.output_rule == "code")) if on]
            # (calib is not None: the check above raised for a missing calib)
            calib.require_p2(" and ".join(uses) + " (--tracker robmot-code implies both)")  # type: ignore[union-attr]
    s = Summary(sequences=len(files), parse_s=time.perf_counter() - t0)
    # built beside OUT and swapped into place: whole or not at all (sim.io.outdir)
    with staged(out, TRACKS, "OUT_DIR") as tmp:
        for f, (seq, boxes, calib) in zip(files, loaded, strict=False):
            t1 = time.perf_counter()
            if tracker is None:
                rows, bbox2d = track_boxes(boxes, seq.n_frames, config)
            else:
                rows, bbox2d = step_boxes(boxes, seq.n_frames, _maker(tracker, config), seq,
                                          calib)
            rows, bbox2d = written_rows(rows, bbox2d, seq, boxes, calib, config, writing)
            if writing.last_frame == "skip" and len(rows):
                keep = rows.frame < seq.n_frames - 1
                rows, bbox2d = rows.take(keep), bbox2d[keep]
            rows, bbox2d, ended = bounded_rows(rows, bbox2d, calib, boxes.ego_pose,
                                               writing.point, f)
            s.left_bounds += ended
            t2 = time.perf_counter()
            write_rows(tmp / f"{sequence_name(f)}.txt", rows, bbox2d, calib, boxes.ego_pose,
                       writing.point)
            s.track_s += t2 - t1
            s.write_s += time.perf_counter() - t2
            s.frames += seq.n_frames
            s.boxes += len(seq)
            s.tracks += rows.n_tracks
            s.rows += len(rows)
    s.seconds = time.perf_counter() - t0
    return s
