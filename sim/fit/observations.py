"""What the profile fits see: KITTI label boxes and a detector's boxes matched frame by frame.

    obs = collect(labels_dir, det_dir, calib_dir, sequences, gate=2.0)

Label boxes of the vehicle classes (Car, Van, Truck, Tram) and detections, Hungarian on BEV
centre distance in the LiDAR frame (sim.fit.match), pairs within `gate` metres; every detection
is then TRUE (matched to a Car label), OTHER (to a Van, Truck or Tram), DUPLICATE (unmatched,
within `gate` of a matched label box), DONTCARE (unmatched, its 2D box more than half inside a
DontCare region) or FALSE (the rest). The label boxes' range, visible fraction and crop position
come from the testbed's own geometry (a `kitti` source seen with `view: source` and `occlusion:
height`). The fits of sim.fit (sim.fit.profile) and the diagnostics read `Observations`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sim.base.errors import UserError
from sim.base.frames import KIND_CODE
from sim.fit.match import match_frame
from sim.io.kitti import read_sequence, to_lidar
from sim.sensor.visibility import sensor_frame_visibility
from sim.truth.kitti import KITTI_KINDS, KittiSource

VEHICLE_TYPES = ("Car", "Van", "Truck", "Tram")
TRUE, OTHER, DUPLICATE, DONTCARE, FALSE = range(5)


@dataclass
class Observations:
    """Everything the fits need, pooled over the sequences (struct of arrays)."""

    frames: int = 0
    fov_deg: list = field(default_factory=list)       # per sequence, with its frame count
    # label vehicle boxes
    l_seq: list = field(default_factory=list)
    l_frame: list = field(default_factory=list)
    l_id: list = field(default_factory=list)
    l_kind: list = field(default_factory=list)         # KITTI type
    l_r: list = field(default_factory=list)
    l_v: list = field(default_factory=list)
    l_xy: list = field(default_factory=list)
    l_xyz: list = field(default_factory=list)
    l_lwh: list = field(default_factory=list)
    l_yaw: list = field(default_factory=list)
    l_det: list = field(default_factory=list)          # matched detection (global index) or -1
    l_occ: list = field(default_factory=list)          # KITTI occluded / truncated of the label
    l_trunc: list = field(default_factory=list)
    l_box2d: list = field(default_factory=list)        # the label's own 2D box [px]
    # detections
    d_seq: list = field(default_factory=list)
    d_frame: list = field(default_factory=list)
    d_xyz: list = field(default_factory=list)
    d_lwh: list = field(default_factory=list)
    d_yaw: list = field(default_factory=list)
    d_score: list = field(default_factory=list)
    d_box2d: list = field(default_factory=list)        # the detection's 2D box [px]
    d_class: list = field(default_factory=list)
    d_label: list = field(default_factory=list)        # matched / nearest matched label or -1
    d_bearing_share: list = field(default_factory=list)  # 0 right edge .. 1 left edge of FOV

    def finish(self) -> Observations:
        for k, v in list(vars(self).items()):
            if isinstance(v, list) and k != "fov_deg":
                setattr(self, k, np.concatenate(v) if v else np.zeros(0))
        return self


def collect(labels_dir, det_dir, calib_dir, sequences, gate: float = 2.0) -> Observations:
    obs = Observations()
    n_lab = n_det = 0
    for seq in sequences:
        src = KittiSource(seq, Path(labels_dir), Path(calib_dir), None)
        view = src.sensor_view()
        width, centre = view["fov_deg"], view["fov_centre_deg"]
        obs.fov_deg.append((width, src.native_frames))
        det_file = sequence_file(det_dir, seq, "detections")
        dseq = read_sequence(det_file)
        dets = to_lidar(dseq, src.camera.calib)
        if len(dseq) and not dseq.has_score:
            raise UserError(f"{det_file}: detections need a score column")
        lab = src.labels
        dc_rows = np.flatnonzero(lab.type == "DontCare")
        d_order = np.argsort(dets.frame, kind="stable")
        d_cut = np.searchsorted(dets.frame[d_order], np.arange(src.native_frames + 1))
        dc_frame = lab.frame[dc_rows]
        key = lab.frame.astype(np.int64) * (1 << 32) + lab.track_id
        korder = np.argsort(key, kind="stable")
        for tf in src.frames():
            f = tf.frame
            veh = np.flatnonzero(np.isin(tf.kind, _VEHICLE_CODES))
            _, _, r, vis, _ = sensor_frame_visibility(
                tf.xyz, tf.lwh, tf.yaw, tf.ego_pose, np.zeros((0, 4)), 1440, width, centre, True)
            di = d_order[d_cut[f]:d_cut[f + 1]]
            ti, dj = match_frame(tf.xyz[veh, :2], dets.xyz[di, :2], gate)
            l_det = np.full(veh.size, -1, np.int64)
            l_det[ti] = n_det + np.arange(di.size)[dj]
            types = np.array([_KITTI_OF[int(k)] for k in tf.kind[veh]], dtype="<U8")
            # detections of this frame
            cls = np.full(di.size, FALSE, np.int64)
            lbl = np.full(di.size, -1, np.int64)
            cls[dj] = np.where(types[ti] == "Car", TRUE, OTHER)
            lbl[dj] = n_lab + ti
            un = np.setdiff1d(np.arange(di.size), dj)
            if un.size and ti.size:
                dd = np.linalg.norm(dets.xyz[di[un], None, :2] - tf.xyz[veh[ti]][None, :, :2],
                                    axis=2)
                near = dd.min(axis=1) <= gate
                cls[un[near]] = DUPLICATE
                lbl[un[near]] = n_lab + ti[np.argmin(dd[near], axis=1)]
            rest = un[cls[un] == FALSE]
            if rest.size:
                dc = dc_rows[dc_frame == f]
                if dc.size:
                    inside = _ioa(dseq.bbox2d[di[rest]], lab.bbox2d[dc]).max(axis=1) > 0.5
                    cls[rest[inside]] = DONTCARE
            xy = dets.xyz[di, :2]
            bearing = np.degrees(np.arctan2(xy[:, 1], xy[:, 0]))
            obs.d_bearing_share.append(np.clip((bearing - (centre - width / 2)) / width, 0, 1))
            obs.d_seq.append(np.full(di.size, int(seq)))
            obs.d_frame.append(np.full(di.size, f))
            obs.d_xyz.append(dets.xyz[di])
            obs.d_lwh.append(dets.lwh[di])
            obs.d_yaw.append(dets.yaw[di])
            obs.d_score.append(dets.score[di])
            obs.d_class.append(cls)
            obs.d_label.append(lbl)
            obs.l_seq.append(np.full(veh.size, int(seq)))
            obs.l_frame.append(np.full(veh.size, f))
            obs.l_id.append(tf.ids[veh])
            obs.l_kind.append(types)
            obs.l_r.append(r[veh])
            obs.l_v.append(vis[veh])
            obs.l_xy.append(tf.xyz[veh, :2])
            obs.l_xyz.append(tf.xyz[veh])
            obs.l_lwh.append(tf.lwh[veh])
            obs.l_yaw.append(tf.yaw[veh])
            obs.l_det.append(l_det)
            rows = korder[np.searchsorted(key[korder], f * (1 << 32) + tf.ids[veh])]
            obs.l_occ.append(lab.occluded[rows])
            obs.l_trunc.append(lab.truncated[rows])
            obs.l_box2d.append(lab.bbox2d[rows])
            obs.d_box2d.append(dseq.bbox2d[di])
            n_lab += veh.size
            n_det += di.size
        obs.frames += src.native_frames
    return obs.finish()


def _ioa(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(A,B) intersection of 2D boxes a with b over the area of a (TrackEval's box_ioa)."""
    iw = np.minimum(a[:, None, 2], b[None, :, 2]) - np.maximum(a[:, None, 0], b[None, :, 0])
    ih = np.minimum(a[:, None, 3], b[None, :, 3]) - np.maximum(a[:, None, 1], b[None, :, 1])
    area = np.maximum((a[:, 2] - a[:, 0]) * (a[:, 3] - a[:, 1]), 1e-9)[:, None]
    return np.clip(iw, 0, None) * np.clip(ih, 0, None) / area


def sequence_file(folder, seq: str, what: str) -> Path:
    for p in (Path(folder) / f"{seq}.txt", Path(folder) / f"{seq}.txt.gz"):
        if p.is_file():
            return p
    raise UserError(f"{Path(folder) / (seq + '.txt')}: no {what} file for sequence {seq}")


def _codes():
    of = {KIND_CODE[KITTI_KINDS[t]]: t for t in VEHICLE_TYPES}
    return np.array(sorted(of)), of


_VEHICLE_CODES, _KITTI_OF = _codes()
