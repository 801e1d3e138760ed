"""Rerun recordings of a run: truth, detections, tracks and the tracker's inner state.

Entity tree (world frame, metres, z up):

    world/truth                 Boxes3D per vehicle (label = id, class = kind); vehicles that are
                                not evaluable (hidden, out of range / view) grey, translucent, thin
    world/detections            Boxes3D coloured by origin (true green, ghost magenta, clutter
                                orange, duplicate cyan), label = native score
    world/tracks/confirmed      confirmed and matched this frame: thick, colour by track id
    world/tracks/coasting       confirmed, no detection this frame (predicted box): translucent
    world/tracks/unconfirmed    not (yet) confirmed: thin, translucent
    world/tracks/trails         LineStrips3D of each track's last `trail_length` positions
    world/tracks/covariance     2σ ellipses of P's (x, y) diagonal
    world/occluders             static: walls as a translucent mesh plus outlines
    world/ego                   Transform3D = the LiDAR→world pose; children box, range, fov
    tracks/certainty/<id>       Scalars: the validity score f_t of each track
    tracks/P/<id>               Scalars, two series P_xx, P_yy: position variances [m²] (the
                                cache drops a track once one exceeds σ_est_certainty)
    metrics/counts/...          per-frame counts (confirmed, coasting, reported on a ghost, ...)
    metrics/run/...             the caller's per-frame metrics, if given
    config                      TextDocument: the run's resolved configuration

Timelines: `frame` (sequence) and `sim_time` (duration, seconds). The recording id is a
uuid5 of the run id, so re-recording a run replaces it in the viewer instead of adding one.

Why columnar: one `rr.log` costs ~0.1–0.3 ms, and a frame has ~10 entity groups plus per-track
series; the tracker itself takes ~1–2 ms per frame. The recorder therefore keeps each frame's
arrays in memory and sends every `flush_every` frames one `send_columns` call per entity,
which keeps recording well inside the 30 % budget (benchmarks/bench_rerun.py).
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import uuid
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import rerun as rr
import rerun.blueprint as rrb

from robmot.projection import to_world
from sim.base.frames import KINDS, ORIGIN_GHOST, ORIGINS
from sim.viz import style
from sim.viz.load import run_occluders

APP_ID = "robmot"
# fixed namespace for recording ids: uuid5(namespace, run_id) is the same on every machine
_RUN_NAMESPACE = uuid.UUID("6f1c3c1e-2a57-5e0b-9d0e-7b3f0f6a2c11")



def recording_id_for(run_id: str) -> str:
    """The deterministic Rerun recording id of a run."""
    return str(uuid.uuid5(_RUN_NAMESPACE, str(run_id)))


class _Table:
    """Rows of one kind (truth, detections or tracks) for the buffered frames, column by column."""

    def __init__(self):
        self.clear()

    def clear(self):
        self.counts: list[int] = []
        self.cols: dict[str, list[np.ndarray]] = {}

    def add(self, n: int, **cols: np.ndarray) -> None:
        self.counts.append(n)
        for k, v in cols.items():
            self.cols.setdefault(k, []).append(v)

    def take(self) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        counts = np.asarray(self.counts, dtype=np.int64)
        cols = {k: np.concatenate(v) for k, v in self.cols.items()}
        self.clear()
        return counts, cols


class RunRecorder:
    """Stream one run into an .rrd file, frame by frame.

    path              output .rrd file (parent folders are created)
    run_id            stable name of the run (e.g. "occlusion-seed7"); gives the recording id
    occluders         static BEV polygons, each (K,2) world [m]
    sensor_range      LiDAR range [m];  fov_deg  horizontal field of view [deg] (360 = all round)
    config_text       the resolved configuration, shown as a text document
    flush_every       frames kept in memory between two columnar sends (None: until close)
    trail_length      positions in each track's trail
    series_min_frames a track gets certainty / P time series once it has been matched in this
                      many frames or has been confirmed: a ghost seen once and coasting until
                      the cache drops it is not worth a plot, and every series costs chunks
                      (see module docstring); its boxes are recorded all the same
    """

    def __init__(self, path: str | Path, run_id: str, *, occluders=(), sensor_range: float = 80.0,
                 fov_deg: float = 360.0, config_text: str = "", flush_every: int | None = 500,
                 trail_length: int = 20, series_min_frames: int = 5, summary_text: str = "",
                 application_id: str = APP_ID):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.run_id = str(run_id)
        self.recording_id = recording_id_for(self.run_id)
        self.sensor_range, self.fov_deg = float(sensor_range), float(fov_deg)
        self.flush_every = None if flush_every is None else max(1, int(flush_every))
        self.trail_length = max(2, int(trail_length))
        self.series_min_frames = max(1, int(series_min_frames))
        self.rec = rr.RecordingStream(application_id, recording_id=self.recording_id,
                                      send_properties=False)
        self.rec.save(self.path, default_blueprint=blueprint())
        self.rec.send_recording_name(self.run_id)
        self._frames: list[int] = []
        self._times: list[float] = []
        self._poses: list[np.ndarray] = []
        self._metrics: list[dict] = []
        self._truth, self._dets, self._tracks = _Table(), _Table(), _Table()
        self._trail_ids = np.zeros(0, dtype=np.int64)
        self._trail = np.zeros((0, self.trail_length, 3), dtype=np.float32)
        self._series_ids = np.zeros(0, dtype=np.int64)     # tracks that have time series
        self._pending: dict[str, np.ndarray] | None = None  # young tracks' rows, not yet sent
        self._ego_logged = False
        self._closed = False
        self._log_static(list(occluders), config_text, summary_text)

    # ------------------------------------------------------------------ public API
    def log_frame(
        self, frame_index: int, t: float, truth, sensor, tracks, metrics: dict | None = None
    ):
        """Record one frame: TruthFrame, SensorFrame (LiDAR frame), robmot.Tracks (world).

        Only appends this frame's arrays; the work is done, vectorised, at `flush`."""
        if self._closed:
            raise RuntimeError(f"RunRecorder({self.path}): log_frame after close")
        if not self._ego_logged:
            self._log_ego_static(truth.ego_pose)
        self._frames.append(int(frame_index))
        self._times.append(float(t))
        self._poses.append(truth.ego_pose)
        self._metrics.append(_flat("run", metrics) if metrics else {})
        n = len(truth)
        ev = np.asarray(sensor.evaluable, dtype=bool)
        self._truth.add(n, xyz=truth.xyz, lwh=truth.lwh, yaw=truth.yaw, ids=truth.ids,
                        kind=truth.kind, evaluable=ev if ev.shape[0] == n else np.ones(n, bool))
        d = sensor.detections
        xyz, yaw = to_world(d.xyz, d.yaw, truth.ego_pose)
        self._dets.add(len(d), xyz=xyz, lwh=d.lwh, yaw=yaw, score=d.score,
                       origin=np.asarray(sensor.origin, dtype=np.int64))
        tr = tracks
        self._tracks.add(len(tr), ids=tr.ids, xyz=tr.xyz, lwh=tr.lwh, yaw=tr.yaw,
                         P_xx=tr.P_diag[:, 0], P_yy=tr.P_diag[:, 1], certainty=tr.certainty,
                         confirmed=tr.confirmed, matched=tr.matched, reported=tr.reported,
                         det_index=tr.det_index, trail=self._trails(tr.ids, tr.xyz))
        if self.flush_every is not None and len(self._frames) >= self.flush_every:
            self.flush()

    def flush(self) -> None:
        """Send what is buffered: one columnar chunk per entity."""
        if not self._frames:
            return
        frames = np.asarray(self._frames, dtype=np.int64)
        times = np.asarray(self._times, dtype=np.float64)
        idx = _indexes(frames, times)
        truth, dets, tracks = self._truth.take(), self._dets.take(), self._tracks.take()
        self._send_truth(idx, *truth)
        self._send_detections(idx, *dets)
        self._send_tracks(idx, *tracks)
        self._send_ego(idx)
        self._send_counts(frames, times, truth, dets, tracks)
        self._send_series(frames, times, *tracks)
        self._send_metrics(frames, times)
        self._frames, self._times, self._poses, self._metrics = [], [], [], []

    def close(self) -> None:
        if self._closed:
            return
        self.flush()
        self._send_series_rows(self._pending)   # young tracks still alive at the end
        self._pending = None
        self.rec.flush()
        self.rec.disconnect()   # finishes the .rrd (footer)
        self._closed = True

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ------------------------------------------------------------------ per frame
    def _trails(self, ids, xyz) -> np.ndarray:
        """Last K positions per track, (T,K,3); a young track's trail repeats its first point."""
        K = self.trail_length
        trail = np.repeat(xyz.astype(np.float32)[:, None, :], K, axis=1)
        prev_ids = self._trail_ids
        if prev_ids.size and ids.size:
            order = np.argsort(prev_ids, kind="stable")
            pos = np.minimum(np.searchsorted(prev_ids[order], ids), prev_ids.size - 1)
            hit = prev_ids[order][pos] == ids
            trail[hit, :-1] = self._trail[order[pos[hit]], 1:]
        self._trail_ids, self._trail = ids, trail
        return trail

    # ------------------------------------------------------------------ sending
    def _boxes(self, entity, idx, counts, c, colors, radii, labels, **extra):
        arch = rr.Boxes3D.columns(
            centers=c["xyz"].astype(np.float32),
            half_sizes=0.5 * c["lwh"].astype(np.float32),
            quaternions=style.yaw_quaternions(c["yaw"]),
            colors=colors,
            radii=np.asarray(radii, dtype=np.float32),
            labels=labels,
            **extra,
        )
        self.rec.send_columns(entity, indexes=idx, columns=arch.partition(counts))

    def _send_truth(self, idx, counts, c):
        ev = c["evaluable"]
        colors = np.where(ev[:, None], style.TRUTH_RGBA, style.HIDDEN_RGBA).astype(np.uint8)
        ids = _str(c["ids"])
        labels = pc.if_else(pa.array(ev), ids, pc.binary_join_element_wise(ids, " hidden", ""))
        self._boxes("world/truth", idx, counts, c, colors, np.where(ev, 0.05, 0.02), labels,
                    class_ids=c["kind"].astype(np.uint16))

    def _send_detections(self, idx, counts, c):
        colors = style.ORIGIN_RGBA[c["origin"]]
        labels = _str(np.round(c["score"], 2))
        self._boxes("world/detections", idx, counts, c, colors, np.full(len(colors), 0.03), labels)

    def _send_tracks(self, idx, counts, c):
        n_frames = counts.shape[0]
        row_frame = np.repeat(np.arange(n_frames), counts)
        # 0 confirmed and matched, 1 confirmed and coasting, 2 not confirmed
        group = np.where(c["confirmed"], np.where(c["matched"], 0, 1), 2)
        labels_all = pc.binary_join_element_wise(
            _str(c["ids"]), " f=", _str(np.rint(c["certainty"]).astype(np.int64)), ""
        )
        for g, (name, alpha, radius) in enumerate(
            (("confirmed", 255, 0.10), ("coasting", 110, 0.10), ("unconfirmed", 140, 0.03))
        ):
            m = group == g
            sub = {k: c[k][m] for k in ("xyz", "lwh", "yaw")}
            self._boxes(f"world/tracks/{name}", idx, np.bincount(row_frame[m], minlength=n_frames),
                        sub, style.track_rgba(c["ids"][m], alpha), np.full(int(m.sum()), radius),
                        labels_all.filter(pa.array(m)))
        colors = style.track_rgba(c["ids"], 200)
        for entity, strips in (
            ("world/tracks/trails", c["trail"]),
            (
                "world/tracks/covariance",
                style.ellipses(c["xyz"][:, :2], c["P_xx"], c["P_yy"], c["xyz"][:, 2]),
            ),
        ):
            arch = rr.LineStrips3D.columns(strips=strips, colors=colors)
            self.rec.send_columns(entity, indexes=idx, columns=arch.partition(counts))

    def _send_ego(self, idx):
        poses = np.asarray(self._poses)
        arch = rr.Transform3D.columns(translation=poses[:, :3, 3].astype(np.float32),
                                      mat3x3=list(poses[:, :3, :3]))
        self.rec.send_columns(
            "world/ego", indexes=idx, columns=arch.partition(np.ones(len(poses), int))
        )

    def _send_counts(self, frames, times, truth, dets, tracks):
        """Per-frame counts that explain a run at a glance (vectorised over the buffer)."""
        nf = frames.shape[0]
        (tc, t), (dc, d), (kc, k) = truth, dets, tracks
        t_row, d_row, k_row = (np.repeat(np.arange(nf), c) for c in (tc, dc, kc))
        per_origin = np.bincount(d_row * len(ORIGINS) + d["origin"],
                                 minlength=nf * len(ORIGINS)).reshape(nf, len(ORIGINS))
        # the detection each reported track was associated with, as a row of this buffer
        di = k["det_index"]
        valid = k["reported"] & (di >= 0) & (di < dc[k_row])
        det_row = (np.cumsum(dc) - dc)[k_row] + np.where(valid, di, 0)
        on_ghost = valid & (d["origin"][det_row] == ORIGIN_GHOST) if d["origin"].size else valid

        def per_frame(rows, weights):
            return np.bincount(rows, weights=weights.astype(np.float64), minlength=nf)

        values = {f"counts/detections/{name}": per_origin[:, i] for i, name in enumerate(ORIGINS)}
        values.update({
            "counts/truth/evaluable": per_frame(t_row, t["evaluable"]),
            "counts/truth/hidden": per_frame(t_row, ~t["evaluable"]),
            "counts/tracks/confirmed": per_frame(k_row, k["confirmed"]),
            "counts/tracks/unconfirmed": per_frame(k_row, ~k["confirmed"]),
            "counts/tracks/coasting": per_frame(k_row, k["confirmed"] & ~k["matched"]),
            "counts/tracks/reported": per_frame(k_row, k["reported"]),
            "counts/tracks/reported_on_ghost": per_frame(k_row, on_ghost),
        })
        idx = _indexes(frames, times)
        for name, v in values.items():
            self.rec.send_columns(f"metrics/{name}", indexes=idx,
                                  columns=rr.Scalars.columns(scalars=np.asarray(v, np.float64)))

    def _send_series(self, frames, times, counts, c):
        """Certainty and P per track; young tracks wait in `_pending` until they qualify."""
        rows = {"frame": np.repeat(frames, counts), "t": np.repeat(times, counts), "ids": c["ids"],
                "certainty": c["certainty"], "P_xx": c["P_xx"], "P_yy": c["P_yy"],
                "confirmed": c["confirmed"], "matched": c["matched"]}
        if self._pending is not None:
            rows = {k: np.concatenate([self._pending[k], v]) for k, v in rows.items()}
        ids, n_matched = np.unique(rows["ids"][rows["matched"]], return_counts=True)
        ever_confirmed = np.unique(rows["ids"][rows["confirmed"]])
        qualified = np.union1d(ids[n_matched >= self.series_min_frames], ever_confirmed)
        self._series_ids = np.union1d(self._series_ids, qualified)
        send = np.isin(rows["ids"], self._series_ids)
        alive = np.isin(rows["ids"], c["ids"][counts.sum() - counts[-1]:]) if counts.size else send
        keep = ~send & alive           # young tracks still alive: decide at the next flush
        self._pending = {k: v[keep] for k, v in rows.items()} if keep.any() else None
        self._send_series_rows({k: v[send] for k, v in rows.items()})

    def _send_series_rows(self, rows) -> None:
        if rows is None or not rows["ids"].size:
            return
        order = np.argsort(rows["ids"], kind="stable")   # stable: time order within a track
        uniq, start = np.unique(rows["ids"][order], return_index=True)
        for tid, sl in zip(uniq, np.split(order, start[1:]), strict=False):
            idx = _indexes(rows["frame"][sl], rows["t"][sl])
            self.rec.send_columns(f"tracks/certainty/{tid}", indexes=idx,
                                  columns=rr.Scalars.columns(scalars=rows["certainty"][sl]))
            # P_xx and P_yy as two series of one entity: one chunk per track instead of two
            P = np.stack([rows["P_xx"][sl], rows["P_yy"][sl]], axis=1)
            self.rec.send_columns(f"tracks/P/{tid}", indexes=idx,
                                  columns=rr.Scalars.columns(scalars=P))

    def _send_metrics(self, frames, times) -> None:
        names = sorted({k for m in self._metrics for k in m})
        for name in names:
            has = np.array([name in m for m in self._metrics])
            v = np.array([m[name] for m in self._metrics if name in m], dtype=np.float64)
            self.rec.send_columns(f"metrics/{name}", indexes=_indexes(frames[has], times[has]),
                                  columns=rr.Scalars.columns(scalars=v))

    # ------------------------------------------------------------------ static content
    def _log_static(self, occluders, config_text: str, summary_text: str) -> None:
        log = self.rec.log
        log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        log(
            "world/truth", rr.AnnotationContext([(i, k) for i, k in enumerate(KINDS)]), static=True
        )
        log("config", rr.TextDocument(config_text or "(no configuration given)",
                                      media_type=rr.MediaType.TEXT), static=True)
        if summary_text:
            log(
                "summary", rr.TextDocument(summary_text, media_type=rr.MediaType.TEXT), static=True
            )
        if occluders:
            verts, tris, outlines = _extrude(occluders, style.OCCLUDER_HEIGHT)
            log("world/occluders/walls", rr.Mesh3D(vertex_positions=verts, triangle_indices=tris,
                                                   albedo_factor=[140, 110, 80, 110]), static=True)
            log("world/occluders/outline", rr.LineStrips3D(outlines, colors=style.OCCLUDER_RGBA,
                                                           radii=0.05), static=True)
        for i, name in enumerate(ORIGINS):  # count plots in the detections' colours
            log(f"metrics/counts/detections/{name}",
                rr.SeriesLines(colors=style.ORIGIN_RGBA[i, :3], names=name), static=True)

    def _log_ego_static(self, pose: np.ndarray) -> None:
        """Ego box, range circle and FOV wedge in the LiDAR frame, on the ground (world z = 0)."""
        ground = -float(pose[2, 3])
        ln, w, h = style.EGO_LWH
        log = self.rec.log
        log(
            "world/ego/box",
            rr.Boxes3D(
                centers=[[0.0, 0.0, ground + h / 2]],
                sizes=[[ln, w, h]],
                colors=style.EGO_RGBA,
                labels="ego",
                radii=0.08,
            ),
            static=True,
        )
        circle, wedge = style.fov_outline(self.sensor_range, self.fov_deg)
        log("world/ego/range", rr.LineStrips3D([np.c_[circle, np.full(len(circle), ground)]],
                                               colors=style.EGO_RGBA, radii=0.06), static=True)
        if len(wedge):
            log(
                "world/ego/fov",
                rr.LineStrips3D(
                    [np.c_[wedge, np.full(len(wedge), ground)]],
                    colors=[120, 170, 255, 255],
                    radii=0.06,
                ),
                static=True,
            )
        self._ego_logged = True


# ---------------------------------------------------------------------- helpers
def _indexes(frames, times):
    return [rr.TimeColumn("frame", sequence=np.asarray(frames, dtype=np.int64)),
            rr.TimeColumn("sim_time", duration=np.asarray(times, dtype=np.float64))]


def _str(values: np.ndarray) -> pa.Array:
    """Numbers as an Arrow string array (vectorised; np.char would loop in Python)."""
    return pc.cast(pa.array(values), pa.string())


def _flat(prefix: str, metrics: dict) -> dict:
    """Numeric leaves of a (nested) metrics dict as `prefix/a/b` -> float; others are skipped."""
    out = {}
    for k, v in metrics.items():
        key = f"{prefix}/{k}"
        if isinstance(v, dict):
            out.update(_flat(key, v))
        elif isinstance(v, (bool, int, float, np.integer, np.floating, np.bool_)) and np.isfinite(
            v
        ):
            out[key] = float(v)
    return out


def _extrude(polygons, height: float):
    """Walls of BEV polygons as one triangle mesh, plus closed top/bottom outlines and edges."""
    verts, tris, outlines, base = [], [], [], 0
    for poly in polygons:
        p = np.asarray(poly, dtype=np.float32).reshape(-1, 2)
        k = p.shape[0]
        if k < 2:
            continue
        bottom = np.c_[p, np.zeros(k, np.float32)]
        top = np.c_[p, np.full(k, height, np.float32)]
        verts.append(np.vstack([bottom, top]))
        i = np.arange(k)
        j = (i + 1) % k
        tris.append(
            base + np.concatenate([np.stack([i, j, k + j], 1), np.stack([i, k + j, k + i], 1)])
        )
        base += 2 * k
        outlines += [np.vstack([bottom, bottom[:1]]), np.vstack([top, top[:1]])]
        outlines += [np.stack([bottom[m], top[m]]) for m in range(k)]
    if not verts:
        return np.zeros((0, 3)), np.zeros((0, 3), np.uint32), []
    return np.vstack(verts), np.vstack(tris).astype(np.uint32), outlines


def blueprint() -> rrb.Blueprint:
    """3D world on the left; track series, counts, metrics and the configuration on the right."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="world", name="world"),
            rrb.Vertical(
                rrb.Tabs(
                    rrb.TimeSeriesView(origin="tracks/certainty", name="certainty f_t"),
                    rrb.TimeSeriesView(
                        origin="tracks/P",
                        name="P_xx, P_yy [m²]",
                        defaults=[rr.SeriesLines.from_fields(names=["P_xx", "P_yy"])],
                    ),
                ),
                rrb.Tabs(
                    rrb.TimeSeriesView(origin="metrics/counts", name="counts"),
                    rrb.TimeSeriesView(origin="metrics/run", name="run metrics"),
                ),
                rrb.Tabs(
                    rrb.TextDocumentView(origin="config", name="configuration"),
                    rrb.TextDocumentView(origin="summary", name="metrics summary"),
                ),
            ),
            column_shares=[3, 2],
        ),
    )


def record_run(path, run_id, truth, sensor, tracks, occluders=(), sensor_range: float = 80.0,
               fov_deg: float = 360.0, config_text: str = "", metrics: list[dict] | None = None,
               summary_text: str = "") -> Path:
    """Record a finished run (lists of TruthFrame, SensorFrame, Tracks, one per frame)."""
    if not (len(truth) == len(sensor) == len(tracks)):
        raise ValueError(f"record_run: truth, sensor and tracks differ in length "
                         f"({len(truth)}, {len(sensor)}, {len(tracks)})")
    with RunRecorder(path, run_id, occluders=occluders, sensor_range=sensor_range,
                     fov_deg=fov_deg, config_text=config_text, summary_text=summary_text) as rec:
        for i, (tf, sf, tr) in enumerate(zip(truth, sensor, tracks, strict=False)):
            rec.log_frame(tf.frame, tf.t, tf, sf, tr, metrics[i] if metrics else None)
    return Path(path)


def run_id_of(result) -> str:
    """Stable run name from what determines a run: scenario, seed, tracker."""
    return f"{result.scenario.name}-seed{result.scenario.seed}-{result.tracker_name}"


def log_run(result, path, *, occluders=None, config_text: str | None = None) -> Path:
    """Record a sim.run.runner.RunResult (what `robmot run --rerun FILE` calls)."""
    import yaml  # optional: yaml (the testbed extra)


    sc = result.scenario
    if config_text is None:
        cfg = result.out_dir / "config.yaml" if result.out_dir is not None else None
        config_text = cfg.read_text() if cfg is not None and cfg.is_file() else \
            yaml.safe_dump(sc.to_dict(), sort_keys=False, width=100)
    # start-up: loads numpy, scipy, numba, yaml
    from sim.metrics.units import UNITS_TEXT, for_output

    # as metrics.json has it: rates in percent, said on the first line
    summary = for_output(result.metrics).get("summary") if result.metrics else None
    summary_text = (f"{UNITS_TEXT}\n" + json.dumps(summary, indent=2, sort_keys=True, default=str)
                    if summary else "")
    return record_run(path, run_id_of(result), result.truth, result.sensor, result.tracks,
                      occluders=run_occluders(result) if occluders is None else occluders,
                      sensor_range=sc.sensor.range_max, fov_deg=sc.sensor.fov_deg,
                      config_text=config_text, summary_text=summary_text)


# ---------------------------------------------------------------------- viewer
def has_display() -> bool:
    """A graphical session exists (X11 or Wayland on Linux; always assumed on macOS/Windows)."""
    if sys.platform.startswith(("darwin", "win")):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def viewer_command(rrd: str | Path) -> list[str]:
    exe = shutil.which("rerun")
    return [exe, str(rrd)] if exe else [sys.executable, "-m", "rerun", str(rrd)]


def open_viewer(rrd: str | Path) -> bool:
    """Open the Rerun viewer on a file, detached; False when there is no display."""
    if not has_display():
        return False
    subprocess.Popen(viewer_command(rrd), start_new_session=True,
                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return True
