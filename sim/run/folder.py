"""The run folder's files, written from a run's truth, sensor frames and tracks.

    truth/0000.txt            labels; not-evaluable truth (hidden, out of range/FOV) as DontCare
    detections/0000.txt       18 columns, track id -1, the detector's native score
    detections_meta/0000.txt  per detection line: frame truth_id origin ghost_id
    tracks/0000.txt           every live track row of every frame: KITTI's 18 columns, then
                              the tracker's state (below); score column = certainty f_t
    metrics.json              sim.metrics.evaluate
    config.yaml               resolved scenario + tracker config, seeds, versions (written last)

KITTI tracking layouts in each frame's ego camera coordinates (sim.io.kitti); a KITTI replay
(sim.run.replay) is written as its sequence's files (its tracks: the reported rows in the 18
columns, as `robmot track` writes them). The folder is built as a hidden sibling and renamed
into place only when complete (sim.io.outdir.staged); sim.run.runner runs the stages.

The tracks layout of a simulated run (32 columns; read_tracks reads it back exactly, so
`robmot run --tracks-from RUN` reproduces the run's metrics.json)::

     1-18  KITTI tracking: frame, track id, type, truncated 0, occluded 0, alpha, 2D box
           -1 -1 -1 -1, h w l, x y z (camera, bottom centre), rotation_y, score = f_t;
           type `Car` for a reported row, `DontCare` for a live row not reported this frame
           (unconfirmed, or coasting unreported), so a KITTI tool scores the reported rows only
    19     reported      1 / 0 (what the type says)
    20     confirmed     1 / 0
    21     matched       1 / 0 (0: coasting)
    22     det_index     index into this frame's rows of detections/0000.txt, -1 when coasting
    23-25  pred_x pred_y pred_z              the prior x_{t|t-1}, world frame [m]
    26-32  world_x world_y world_z world_l world_w world_h world_yaw   the box, world frame [m,
                                                                           rad]
Floats in 23-32 are written exactly (the shortest decimal that reads back as the same float64;
the KITTI columns keep their 6 decimals). A column of `nan` on every row: the tracker did not
provide that field (`provides`, sim.metrics.needs), and the metrics that need it are null.
TrackEval's Kitti2DBox (`robmot eval`) reads the extra columns without using them and drops the
DontCare rows (its Car class filter), so it scores exactly the reported rows. velocity, P and
the detection score are not written (`robmot view` re-simulates a run for them).
"""
from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
import yaml

from robmot.types import Tracks
from sim.base.errors import InputFormatError, UserError
from sim.base.frames import KINDS, SensorFrame, TruthFrame
from sim.io.files import write_atomic
from sim.io.kitti import (
    lidar_to_world,
    read_bytes,
    read_sequence,
    to_lidar,
    write_labels,
    write_tracking,
)
from sim.io.kitti import write_detections as write_kitti_detections
from sim.io.kitti.layout import STATE_COLS
from sim.io.outdir import RUN, staged
from sim.truth.scripted import KIND_DEFAULTS

SEQUENCE = "0000"     # the sequence name of a simulated run's files


def write_run(out_dir: Path, truth: Sequence[TruthFrame], sensor: Sequence[SensorFrame],
              tracks: Sequence[Tracks], metrics: dict[str, Any], config: dict[str, Any],
              replay: Any = None, provided: Any = None) -> None:
    """The run folder; a KITTI replay (sim.run.replay) is written as its sequence's files.
    provided: the Tracks fields the tracker filled (None: all); the others' columns are nan."""
    with staged(out_dir, RUN, "--out") as tmp:
        for sub in ("truth", "detections", "detections_meta", "tracks"):
            (tmp / sub).mkdir(parents=True)
        poses = np.stack([f.ego_pose for f in truth])
        seq = SEQUENCE if replay is None else replay.sequence
        if replay is None:
            write_truth(tmp / "truth" / f"{seq}.txt", truth, sensor, poses)
        else:
            replay.write_truth(tmp / "truth" / f"{seq}.txt")
        write_detections(tmp / "detections" / f"{seq}.txt",
                         tmp / "detections_meta" / f"{seq}.txt", sensor, replay)
        write_tracks(tmp / "tracks" / f"{seq}.txt", tracks, poses, sensor, replay, provided)
        # start-up: loads numpy, scipy, numba
        from sim.metrics.units import for_output  # rates in percent, "units" stated

        (tmp / "metrics.json").write_text(
            json.dumps(for_output(metrics), indent=2, sort_keys=True, allow_nan=False) + "\n")
        (tmp / "config.yaml").write_text(
            yaml.safe_dump(config, sort_keys=False, width=100, default_flow_style=None))


def kitti_types(kind_codes: np.ndarray) -> np.ndarray:
    table = np.array([KIND_DEFAULTS[k][1] for k in KINDS])
    return table[kind_codes.astype(np.int64)]


def occlusion_level(visible: np.ndarray) -> np.ndarray:
    """KITTI `occluded`: 0 fully visible (>= 0.8), 1 partly (>= 0.4), 2 largely (> 0), 3 hidden."""
    return np.select([visible >= 0.8, visible >= 0.4, visible > 0], [0, 1, 2], 3).astype(np.int64)


def _cat(parts: Sequence[np.ndarray], shape_tail: tuple[int, ...] = (),
         dtype: Any = np.float64) -> np.ndarray:
    out: np.ndarray = np.concatenate(parts) if parts else np.zeros((0, *shape_tail), dtype=dtype)
    return out


def write_truth(path: Path, truth: Sequence[TruthFrame], sensor: Sequence[SensorFrame],
                poses: np.ndarray) -> None:
    frame = _cat([np.full(len(f), f.frame, np.int64) for f in truth], dtype=np.int64)
    types = kitti_types(_cat([f.kind for f in truth], dtype=np.int8))
    evaluable = _cat([s.evaluable for s in sensor], dtype=bool)
    types = np.where(evaluable, types, "DontCare")
    write_labels(path, frame, _cat([f.ids for f in truth], dtype=np.int64), types,
                 _cat([f.xyz for f in truth], (3,)), _cat([f.lwh for f in truth], (3,)),
                 _cat([f.yaw for f in truth]), poses=poses,
                 occluded=occlusion_level(_cat([s.visible for s in sensor])))


def write_detections(path: Path, meta_path: Path, sensor: Sequence[SensorFrame],
                     replay: Any = None) -> None:
    frame = _cat([np.full(len(s.detections), i, np.int64) for i, s in enumerate(sensor)],
                 dtype=np.int64)
    d = [s.detections for s in sensor]
    xyz, lwh, yaw = _cat([x.xyz for x in d], (3,)), _cat([x.lwh for x in d], (3,)), \
        _cat([x.yaw for x in d])
    cam = {} if replay is None else {"calib": replay.calib,
                                     "bbox2d": replay.boxes2d(xyz, lwh, yaw)}
    write_kitti_detections(path, frame, xyz, lwh, yaw, _cat([x.score for x in d]), **cam)
    cols = np.column_stack([frame, _cat([s.truth_id for s in sensor], dtype=np.int64),
                            _cat([s.origin for s in sensor], dtype=np.int64),
                            _cat([s.ghost_id for s in sensor], dtype=np.int64)]).astype(np.int64)
    header = (
        "# frame truth_id origin ghost_id  (origin: 0 true, 1 ghost, 2 clutter, 3 duplicate)\n"
    )
    body = "".join(f"{a} {b} {c} {e}\n" for a, b, c, e in cols.tolist())
    write_atomic(meta_path, (header + body).encode())


def write_tracks(path: Path, tracks: Sequence[Tracks], poses: np.ndarray,
                 sensor: Sequence[SensorFrame] | None = None, replay: Any = None,
                 provided: Any = None) -> None:
    """A simulated run's tracks in the state layout (module docstring); a replay's reported
    rows in KITTI's 18 columns with their 2D boxes, as `robmot track` writes them."""
    if replay is None:
        _write_state_tracks(path, tracks, poses, provided)
        return
    rep = [t.take(t.reported) for t in tracks]
    frame = _cat([np.full(len(r), i, np.int64) for i, r in enumerate(rep)], dtype=np.int64)
    score = _cat([r.certainty for r in rep])
    xyz, lwh, yaw = _cat([r.xyz for r in rep], (3,)), _cat([r.lwh for r in rep], (3,)), \
        _cat([r.yaw for r in rep])
    # (a replay always passes its sensor frames)
    cam = {} if replay is None else {"calib": replay.calib,
                                     "bbox2d": _track_boxes2d(rep, sensor, replay)}  # type: ignore[arg-type]
    write_tracking(path, frame, _cat([r.ids for r in rep], dtype=np.int64), "Car", xyz, lwh, yaw,
                   score=np.nan_to_num(score), poses=poses, **cam)


def _track_boxes2d(rep: Sequence[Tracks], sensor: Sequence[SensorFrame],
                   replay: Any) -> np.ndarray:
    """A replay's reported rows' 2D boxes as `robmot track` writes them by default: the
    matched detection's own (projected) box; a coasting row's own box projected. The ego is
    at the identity in a replay, so world = LiDAR frame."""
    out: list[np.ndarray] = []
    for r, s in zip(rep, sensor, strict=False):
        own = r.det_index >= 0
        xyz, lwh, yaw = r.xyz.copy(), r.lwh.copy(), r.yaw.copy()
        d = r.det_index[own]
        xyz[own], lwh[own], yaw[own] = (
            s.detections.xyz[d],
            s.detections.lwh[d],
            s.detections.yaw[d],
        )
        out.append(replay.boxes2d(xyz, lwh, yaw))
    return _cat(out, (4,))


# --------------------------------------------------------------------------------------------
# the state layout of a simulated run's tracks
# --------------------------------------------------------------------------------------------
# Tracks field -> its state columns (sim.io.kitti.layout.STATE_COLS)
STATE_FIELDS = {"reported": ("reported",), "confirmed": ("confirmed",), "matched": ("matched",),
                "det_index": ("det_index",), "xyz_pred": ("pred_x", "pred_y", "pred_z"),
                "xyz": ("world_x", "world_y", "world_z"),
                "lwh": ("world_l", "world_w", "world_h"), "yaw": ("world_yaw",)}
# what a plain 18-column KITTI tracks file carries (its score column: the certainty f_t)
KITTI_FIELDS = frozenset({"ids", "xyz", "lwh", "yaw", "reported", "certainty"})
PLAIN_WHY = "the tracks file has no state columns (a plain 18-column KITTI file)"


def _write_state_tracks(path: Path, tracks: Sequence[Tracks], poses: np.ndarray,
                        provided: Any = None) -> None:
    k = sum(len(t) for t in tracks)
    frame = _cat([np.full(len(t), i, np.int64) for i, t in enumerate(tracks)], dtype=np.int64)

    def field(name: str, tail: tuple[int, ...] = (), dtype: Any = np.float64) -> np.ndarray:
        return _cat([np.asarray(getattr(t, name), dtype) for t in tracks], tail, dtype)

    xyz, lwh, yaw = field("xyz", (3,)), field("lwh", (3,)), field("yaw")
    reported = field("reported", dtype=bool)
    values = {"reported": reported.astype(np.int64),
              "confirmed": field("confirmed", dtype=bool).astype(np.int64),
              "matched": field("matched", dtype=bool).astype(np.int64),
              "det_index": field("det_index", dtype=np.int64),
              "xyz_pred": field("xyz_pred", (3,)), "xyz": xyz, "lwh": lwh, "yaw": yaw}
    cols = {}
    for name, names in STATE_FIELDS.items():
        v = values[name].reshape(k, len(names))
        if provided is not None and name not in provided:
            v = np.full((k, len(names)), np.nan)
        cols.update({c: v[:, i] for i, c in enumerate(names)})
    write_tracking(path, frame, field("ids", dtype=np.int64),
                   np.where(reported, "Car", "DontCare"), xyz, lwh, yaw,
                   score=np.nan_to_num(field("certainty")), poses=poses,
                   extra=[cols[c] for c in STATE_COLS])


@dataclass(frozen=True, eq=False)
class TracksFile:
    """A tracks file read back: world-frame Tracks per frame, the Tracks fields the file
    provided, and why each other field is missing (for metrics.json's "unavailable").
    layout: "state" (a run folder's 32 columns) | "kitti" (17 or 18 columns)."""

    tracks: list[Tracks]
    provided: frozenset[str]
    missing_why: dict[str, str]
    layout: str


def read_tracks(path: str | Path, poses: np.ndarray,
                n_detections: Sequence[int] | None = None) -> TracksFile:
    """A run folder's tracks file (the state layout), or a plain KITTI tracking file another
    tool wrote, as world-frame Tracks of every frame of `poses` (F,4,4 LiDAR->world).

    n_detections: per frame, the number of detections (det_index is checked against it).
    A plain file's rows are all reported; the fields it lacks are filled (matched, confirmed
    True, det_index -1, xyz_pred = xyz) and left out of `provided`. Every malformed state
    value is one InputFormatError naming the file, line and column."""
    # imported here, not at the top: start-up (loads numba, scipy)
    from sim.metrics.needs import TRACK_FIELDS

    path = Path(path)
    n_frames = len(poses)
    seq = read_sequence(path)
    if len(seq) and seq.layout != "tracking":    # an empty file is valid: no tracks
        raise UserError(f"{path}: expected the KITTI tracking layout (with track ids)")
    if len(seq):
        key = seq.frame * (2 * int(np.abs(seq.track_id).max()) + 2) + seq.track_id
        _, first, counts = np.unique(key, return_index=True, return_counts=True)
        if (counts > 1).any():
            i = first[np.flatnonzero(counts > 1)[0]]
            raise UserError(f"{path}: frame {int(seq.frame[i])} has track id "
                            f"{int(seq.track_id[i])} more than once (one row per track and "
                            "frame)")
        if seq.frame.max() >= n_frames:
            raise UserError(f"{path}: frame {int(seq.frame.max())} is beyond the scenario's "
                            f"{n_frames} frames (same scenario and --seed?)")
    k = len(seq)
    boxes = to_lidar(seq)
    xyz, yaw = lidar_to_world(boxes.xyz, boxes.yaw, poses[seq.frame]) if k else (
        np.zeros((0, 3)), np.zeros(0))
    cert = np.where(np.isnan(seq.score), 1.0, seq.score) if k else np.zeros(0)
    f = {"ids": seq.track_id.astype(np.int64), "xyz": xyz, "lwh": boxes.lwh, "yaw": yaw,
         "certainty": cert, "reported": np.ones(k, bool), "confirmed": np.ones(k, bool),
         "matched": np.ones(k, bool), "det_index": np.full(k, -1, np.int64), "xyz_pred": xyz}
    if seq.state is None:
        provided, why, layout = KITTI_FIELDS, dict.fromkeys(TRACK_FIELDS - KITTI_FIELDS,
                                                            PLAIN_WHY), "kitti"
    else:
        have = _state_fields(path, seq, f, n_detections)
        provided = frozenset({"ids", "xyz", "lwh", "yaw", "certainty"} | have)
        why = {name: (f"the tracks file's {', '.join(STATE_FIELDS[name])} column"
                      f"{'s are' if len(STATE_FIELDS[name]) > 1 else ' is'} nan (its tracker "
                      f"did not provide Tracks.{name})") if name in STATE_FIELDS
               else f"a tracks file does not carry Tracks.{name}"
               for name in TRACK_FIELDS - provided}
        layout = "state"
    order = np.argsort(seq.frame, kind="stable")   # within a frame: the file's (tracker's) order
    cut = np.searchsorted(seq.frame[order], np.arange(n_frames + 1))
    tracks = [_frame_tracks(t, order[cut[t]:cut[t + 1]], f) for t in range(n_frames)]
    return TracksFile(tracks, provided, why, layout)


def _frame_tracks(t: int, rows: np.ndarray, f: dict[str, np.ndarray]) -> Tracks:
    n = len(rows)
    return Tracks(ids=f["ids"][rows], xyz=f["xyz"][rows], xyz_pred=f["xyz_pred"][rows],
                  lwh=f["lwh"][rows], yaw=f["yaw"][rows], velocity=np.zeros((n, 2)),
                  P_diag=np.zeros((n, 6)), confirmed=f["confirmed"][rows],
                  certainty=f["certainty"][rows], matched=f["matched"][rows],
                  det_index=f["det_index"][rows], score=f["certainty"][rows],
                  reported=f["reported"][rows], frame=t)


def _state_fields(path: str | Path, seq: Any, f: dict[str, np.ndarray],
                  n_detections: Sequence[int] | None) -> set[str]:
    """Check the state columns, put the provided fields into `f`; the provided fields' names."""
    st, k = seq.state, len(seq)

    def fail(row: int, col: str, problem: str) -> NoReturn:
        raise InputFormatError(path, _line_of_row(path, row),
                               f"column {19 + STATE_COLS.index(col)} '{col}': {problem}")

    have = set()
    for name, names in STATE_FIELDS.items():
        nan = np.column_stack([np.isnan(st[c]) for c in names]).reshape(k, len(names))
        if k == 0 or nan.all():
            continue                              # not provided by the tracker
        if nan.any():
            r, c = np.argwhere(nan)[0]
            fail(int(r), names[c], "nan, though other rows give this field (a whole column "
                 "of nan means 'not provided')")
        v = np.column_stack([st[c] for c in names])
        if name in ("reported", "confirmed", "matched"):
            bad = np.flatnonzero((v[:, 0] != 0) & (v[:, 0] != 1))
            if bad.size:
                fail(int(bad[0]), names[0], f"expected 0 or 1, got {v[bad[0], 0]:g}")
            f[name] = v[:, 0] == 1
        elif name == "det_index":
            d = v[:, 0]
            limit = (np.full(k, np.inf) if n_detections is None
                     else np.asarray(n_detections, np.int64)[seq.frame])
            bad = np.flatnonzero((d != np.round(d)) | (d < -1) | (d >= limit))
            if bad.size:
                i = int(bad[0])
                want = ("an integer >= -1" if n_detections is None else
                        f"an integer from -1 to {int(limit[i]) - 1} (frame {int(seq.frame[i])} "
                        f"has {int(limit[i])} detections)")
                fail(i, names[0], f"expected {want}, got {d[i]:g}")
            f[name] = d.astype(np.int64)
        else:
            f[name] = v[:, 0].copy() if name == "yaw" else v
        have.add(name)
    if "reported" in have:
        dc = seq.type == "DontCare"
        bad = np.flatnonzero(f["reported"] == dc)
        if bad.size:
            i = int(bad[0])
            fail(i, "reported", f"{int(f['reported'][i])} on a {seq.type[i]} row (a reported "
                 "row is Car, a live unreported one DontCare)")
    else:       # a tracker without `reported`: the rows are typed as its output said, but the
        f["reported"] = seq.type != "DontCare"        # field stays not provided
    if "xyz_pred" not in have:
        f["xyz_pred"] = f["xyz"]
    return have


def _line_of_row(path: str | Path, row: int) -> int:
    """1-based line of the row-th box line (blank lines are no rows)."""
    n = -1
    for lineno, raw in enumerate(read_bytes(path).splitlines(), 1):
        if raw.split():
            n += 1
            if n == row:
                return lineno
    return n + 1
