"""KITTI replay: the truth of a real KITTI tracking sequence, from its label file.

    source: {name: kitti, sequence: "0001"}      # labels, calib: the vendored ones by default

Every labelled object of the sequence becomes a truth box in the LiDAR frame (the label's
camera box moved with the sequence's calibration, R_rect · Tr_velo_cam, to its centre), with
its KITTI track id, at 10 Hz, frame f at t = 0.1 f. Classes map to the testbed's kinds:

    Car → car, Van → van, Truck → truck, Tram → bus (the testbed writes a bus as Tram)
    Pedestrian, Person_sitting (Person) → pedestrian, Cyclist → cyclist, Misc → other

The last three only occlude: the simulated vehicle detector never reports them and they are
never evaluated (KITTI's Car evaluation ignores them too). DontCare rows are image regions
without a 3D box: they are not truth boxes here, and a replay's run folder keeps them because its
truth file is the label file itself (sim.run.replay).

**No ego poses.** KITTI's oxts files are not in this repository, so the ego stays at the
identity and the world frame is the LiDAR frame of every frame: parked cars move past the
sensor at the ego's speed, and `velocity` is the velocity relative to the sensor (central
differences of a track's centre). Every real-KITTI figure of this project runs so.

The source also states what a KITTI labeller saw, for a sensor with `view: source`
(sim/sensor/config.py): the left colour camera's horizontal field of view in the LiDAR frame,
from P2 and the image width (KITTI's image size for the camera's focal length: the calibration
files do not state it), and the range of the farthest labelled vehicle.

**Head start** (`head_start`: the detector profile's section of that name, which the runner
passes from the scenario's `noise.profile`; sim/sensor/fitted.py). A real detector already
reports about half of the cars before their KITTI label track begins. With a head start, each
Car label track draws (from the truth seed's own stream, SeedSequence([seed, HEAD_START_STREAM]),
in track-id order, two uniforms per track) whether it has one and its length h by the range of
its first box, and exists h frames earlier (not before frame 0): the first box's size, height
and heading, its centre moved back at the first box's velocity (constant velocity from the
label's first frames). These frames are truth the sensor sees, not labels: the run folder's
truth file is still the label file, so the evaluation scores KITTI's labels only, as it
scores the real detector, whose early boxes are unlabelled too. The real labeller often
marked such a car DontCare before labelling it (about half of CasA's head starts): with the
head start's `dontcare_share`, a head start is so covered with that probability (its own
stream, SeedSequence([seed, HEAD_START_STREAM, DONTCARE_STREAM]), one uniform per track), and
a replay's truth file adds a DontCare row over each of its boxes (sim/run/replay.py), so those
early boxes are not scored either. Without `head_start` the truth is the labels, exactly.
"""
from __future__ import annotations

import hashlib
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.base.errors import ConfigError, UserError
from sim.base.fields import Fields
from sim.base.frames import KIND_CODE, N_VEHICLE_KINDS, TruthFrame
from sim.io import vendored
from sim.io.kitti import read_calib, read_sequence, sequence_files, to_lidar

VERSION = "1"
HEAD_START_STREAM = 0x48454144   # the head start's own stream of the truth seed ("HEAD")
DONTCARE_STREAM = 0x4443         # its DontCare cover's, below it ("DC")
DT = 0.1            # [s] KITTI's 10 Hz
KITTI_KINDS = {"Car": "car", "Van": "van", "Truck": "truck", "Tram": "bus",
               "Pedestrian": "pedestrian", "Person_sitting": "pedestrian", "Person": "pedestrian",
               "Cyclist": "cyclist", "Misc": "other"}
RANGE_STEP = 10.0   # [m] the stated range is the farthest labelled vehicle, rounded up to this
# KITTI's image size per recording day, by the left colour camera's focal length P2[0,0]: the
# calibration files do not state it (KITTI tracking images are 1224-1242 x 370-376 px)
IMAGE_SIZES = {721.5377: (1242, 375), 707.0493: (1224, 370), 718.3351: (1238, 374),
               718.856: (1241, 376)}


@dataclass(frozen=True, eq=False)
class Camera:
    """The labelling camera of one sequence: calibration (velo_to_cam, P2) and image size."""

    calib: object               # sim.io.kitti.Calib with P2
    image_size: tuple[int, int]  # (width, height) [px]

    def fov(self) -> tuple[float, float]:
        """(width, centre) [deg] of the image's horizontal field of view in the LiDAR frame
        (bearing CCW from LiDAR +x): the bearings whose rays project inside [0, width)."""
        left, right = (self.bearing_of_column(u) for u in (0.0, float(self.image_size[0])))
        return left - right, (left + right) / 2

    def bearing_of_column(self, u: float) -> float:
        """Bearing [deg] in the LiDAR frame of the far-away ground ray imaged at column u."""
        P = np.asarray(self.calib.P2, dtype=np.float64)
        r = np.asarray(self.calib.velo_to_cam, dtype=np.float64)[:3, :3]
        # a horizontal LiDAR direction d = (cos b, sin b, 0) images at u = (P r d)_0 / (P r d)_2
        m = P[:, :3] @ r
        # solve (m0 - u m2) · d = 0 for b: a cos b + c sin b = 0
        a, c = m[0, 0] - u * m[2, 0], m[0, 1] - u * m[2, 1]
        return math.degrees(math.atan(-a / c)) if c != 0 else 90.0


class KittiSource:
    """TruthSource over one sequence's labels; reads the file once, up front (cheap)."""

    name = "kitti"

    def __init__(self, sequence: str, labels: Path, calib_dir: Path, n_frames: int | None,
                 head_start=None, seed: int = 0):
        self.sequence = sequence
        self.labels_file = _sequence_file(labels, sequence, "labels", sequence_files)
        self.calib_file = _sequence_file(calib_dir, sequence, "calibration", sequence_files)
        data = self.labels_file.read_bytes()
        self.version = f"{VERSION}-{hashlib.sha256(data).hexdigest()[:12]}-" \
                       f"{hashlib.sha256(self.calib_file.read_bytes()).hexdigest()[:12]}"
        self.labels = read_sequence(self.labels_file)
        if len(self.labels) and self.labels.layout != "tracking":
            raise UserError(
                f"{self.labels_file}: expected KITTI tracking labels (frame, track id, type, ...)"
            )
        calib = read_calib(self.calib_file)
        calib.require_p2("a KITTI replay")
        self.native_frames = self.labels.n_frames
        self.n_frames = self.native_frames if n_frames is None else n_frames
        self.camera = Camera(calib, image_size(calib, self.labels.bbox2d))
        self.occluders: list[np.ndarray] = []
        self.head_start = head_start        # sim.sensor.fitted.HeadStart or None
        self.seed = seed

    # -- what the labeller saw -----------------------------------------------------------------
    def sensor_view(self) -> dict:
        """Sensor fields for `view: source`: the camera's FOV and the labels' reach."""
        width, centre = self.camera.fov()
        b = self._boxes()
        far = [np.hypot(*b["xyz"][i, :2]) for i in np.flatnonzero(b["kind"] < N_VEHICLE_KINDS)]
        reach = max(far, default=80.0)
        return {"fov_deg": round(width, 4), "fov_centre_deg": round(centre, 4),
                "range_max": RANGE_STEP * math.ceil(reach / RANGE_STEP - 1e-9)}

    def resolved_settings(self) -> dict:
        width, centre = self.camera.fov()
        out = {"sequence": self.sequence, "labels_file": self.labels_file.name,
               "frames": self.native_frames, "image_size": list(self.camera.image_size),
               "camera_fov_deg": round(width, 4), "camera_fov_centre_deg": round(centre, 4)}
        if self.head_start is not None:
            heads = self._truth_boxes()["head_starts"]
            out["head_start"] = {"car_label_tracks": int(heads.size),
                                 "with_head_start": int((heads > 0).sum()),
                                 "frames_added": int(heads.sum()),
                                 "covered_by_dontcare":
                                     self._truth_boxes()["head_starts_covered"]}
        return out

    # -- frames --------------------------------------------------------------------------------
    def _boxes(self) -> dict:
        if hasattr(self, "_cache"):
            return self._cache

        lab = self.labels
        keep = np.isin(lab.type, list(KITTI_KINDS)) & (lab.track_id >= 0)
        boxes = to_lidar(lab, self.camera.calib)
        kind = np.array([KIND_CODE[KITTI_KINDS[t]] for t in lab.type[keep]], dtype=np.int8)
        self._cache = {"frame": lab.frame[keep], "ids": lab.track_id[keep],
                       "xyz": boxes.xyz[keep], "lwh": boxes.lwh[keep], "yaw": boxes.yaw[keep],
                       "kind": kind}
        self._cache["velocity"] = _velocity(self._cache["frame"], self._cache["ids"],
                                            self._cache["xyz"][:, :2])
        return self._cache

    def _truth_boxes(self) -> dict:
        """The label boxes, plus the head-start boxes before each Car label track when the
        source has a head start (the module docstring)."""
        if self.head_start is None:
            return self._boxes()
        if hasattr(self, "_truth_cache"):
            return self._truth_cache
        from sim.sensor.fitted import draw_head_starts  # start-up: loads numpy, scipy, numba, yaml

        b = self._boxes()
        car = np.flatnonzero(b["kind"] == KIND_CODE["car"])
        tids = np.unique(b["ids"][car])
        first = np.empty(tids.size, np.int64)
        for j, tid in enumerate(tids):        # the first label box of each Car track
            rows = car[b["ids"][car] == tid]
            first[j] = rows[np.argmin(b["frame"][rows])]
        rng = np.random.default_rng(np.random.SeedSequence([int(self.seed), HEAD_START_STREAM]))
        u = rng.random((tids.size, 2))
        f0 = b["frame"][first].astype(np.int64)
        heads = np.minimum(draw_head_starts(self.head_start,
                                            np.hypot(b["xyz"][first, 0], b["xyz"][first, 1]), u),
                           f0)
        # which head starts the labels cover with DontCare regions (their own stream: the
        # draws above stay as they were)
        dc_rng = np.random.default_rng(np.random.SeedSequence([int(self.seed), HEAD_START_STREAM,
                                                               DONTCARE_STREAM]))
        dc = (dc_rng.random(tids.size) < getattr(self.head_start, "dontcare_share", 0.0)) & \
            (heads > 0)
        parts = {k: [v] for k, v in b.items()}
        covered = [np.zeros(b["frame"].size, bool)]     # per box: a covered head start's
        for j in np.flatnonzero(heads > 0):
            i, k = first[j], np.arange(1, heads[j] + 1)
            v = b["velocity"][i]
            step = np.column_stack([v[0] * DT * k, v[1] * DT * k, np.zeros(k.size)])
            new = {"frame": f0[j] - k, "ids": np.full(k.size, b["ids"][i]),
                   "xyz": b["xyz"][i] - step, "lwh": np.repeat(b["lwh"][i:i + 1], k.size, 0),
                   "yaw": np.full(k.size, b["yaw"][i]), "kind": np.full(k.size, b["kind"][i]),
                   "velocity": np.repeat(v[None], k.size, 0)}
            for key, val in new.items():
                parts[key].append(val.astype(b[key].dtype))
            covered.append(np.full(k.size, dc[j]))
        self._truth_cache = {k: np.concatenate(v) for k, v in parts.items()}
        self._truth_cache["head_starts"] = heads
        self._truth_cache["head_starts_covered"] = int(dc.sum())
        self._truth_cache["covered"] = np.concatenate(covered)
        return self._truth_cache

    def dontcare_head_starts(self) -> dict:
        """The head-start boxes (frame, xyz, lwh, yaw; LiDAR frame) of the Car label tracks
        whose head start the replay's truth covers with DontCare regions (HeadStart.
        dontcare_share); empty without a head start."""
        b = self._truth_boxes()
        m = b["covered"] if "covered" in b else np.zeros(b["frame"].size, bool)
        return {"frame": b["frame"][m].astype(np.int64), "xyz": b["xyz"][m], "lwh": b["lwh"][m],
                "yaw": b["yaw"][m]}

    def frames(self) -> Iterator[TruthFrame]:
        b = self._truth_boxes()
        order = np.lexsort((b["ids"], b["frame"]))      # by frame, then id
        fr = b["frame"][order]
        cut = np.searchsorted(fr, np.arange(self.n_frames + 1))
        pose = np.eye(4)
        for f in range(self.n_frames):
            k = order[cut[f]:cut[f + 1]]
            yield TruthFrame(frame=f, t=round(f * DT, 10), ids=b["ids"][k].astype(np.int64),
                             xyz=b["xyz"][k], lwh=b["lwh"][k], yaw=b["yaw"][k],
                             velocity=b["velocity"][k], kind=b["kind"][k], ego_pose=pose.copy())


def image_size(calib, label_boxes: np.ndarray) -> tuple[int, int]:
    """(width, height) [px] of a sequence's images: KITTI's size for the camera's focal length,
    else the labels' extent (their 2D boxes reach the last pixel row and column)."""
    f = round(float(calib.P2[0, 0]), 4)
    for focal, size in IMAGE_SIZES.items():
        if abs(f - focal) < 1e-3:
            return size
    if not len(label_boxes):
        return 1242, 375
    return (int(math.floor(label_boxes[:, 2].max())) + 1,
            int(math.floor(label_boxes[:, 3].max())) + 1)


def _velocity(frame: np.ndarray, ids: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """(K,2) velocity [m/s] of each box: central difference over the same track's neighbouring
    labelled frames (one-sided at a track's ends, 0 for a single-frame track)."""
    v = np.zeros_like(xy)
    order = np.lexsort((frame, ids))
    i, f, p = ids[order], frame[order], xy[order]
    same_next = np.r_[i[1:] == i[:-1], False]
    same_prev = np.r_[False, i[1:] == i[:-1]]
    nxt = np.where(same_next, np.r_[np.arange(1, len(i)), 0], np.arange(len(i)))
    prv = np.where(same_prev, np.r_[0, np.arange(len(i) - 1)], np.arange(len(i)))
    span = (f[nxt] - f[prv]) * DT
    ok = span > 0
    out = np.zeros_like(p)
    out[ok] = (p[nxt[ok]] - p[prv[ok]]) / span[ok, None]
    v[order] = out
    return v


def _sequence_file(folder: Path, sequence: str, what: str, sequence_files) -> Path:
    files = {p.name.split(".")[0]: p for p in sequence_files(folder, what)}
    if sequence not in files:
        raise UserError(f"{folder}: no {what} file for sequence {sequence} (it has "
                        f"{', '.join(sorted(files)) or 'none'})")
    return files[sequence]


def make_source(settings: dict, *, where: str, seed: int, dt: float,
                n_frames: int | None) -> KittiSource:
    """Factory registered as "kitti" (sim/truth/base.py). `n_frames` None: the sequence's
    own length (a scenario's `duration: null`)."""
    f = Fields(settings, where, "source", ("sequence", "labels", "calib", "head_start"))
    seq = f.raw("sequence")
    if isinstance(seq, int) and not isinstance(seq, bool) and seq >= 0:
        seq = f"{seq:04d}"
    if not isinstance(seq, str) or not seq.isdigit():
        raise f.error("sequence", "a KITTI sequence number such as \"0001\"", seq)
    seq = f"{int(seq):04d}"
    if abs(dt - DT) > 1e-9:
        raise ConfigError(where, "dt", f"{DT} (KITTI labels are 10 Hz)", dt)
    base = Path(where).parent if where and not where.startswith("<") else Path(".")
    labels = _folder(f, "labels", vendored.LABELS, base)
    calib = _folder(f, "calib", vendored.CALIB, base)
    head_start = None
    if f.has("head_start"):         # the detector profile's section (sim.run.runner passes it)
        from sim.sensor.fitted import head_start_from  # start-up: loads numpy, scipy, numba, yaml

        head_start = head_start_from(f, "head_start")
    try:
        src = KittiSource(seq, labels, calib, n_frames, head_start=head_start, seed=seed)
    except UserError as exc:      # a missing or malformed label / calibration file
        raise ConfigError(where, "source.sequence", f"a sequence with readable labels and "
                          f"calibration ({exc})", seq) from None
    if n_frames is not None and n_frames > src.native_frames:
        raise ConfigError(where, "duration", f"at most the sequence's {src.native_frames} frames "
                          f"({src.native_frames * DT:g} s), or null for all of them",
                          round(n_frames * DT, 6))
    return src


def _folder(f: Fields, key: str, default: Path, base: Path) -> Path:
    v = f.string(key, None)
    if v is None:
        return default
    p = Path(v)
    return p if p.is_absolute() else base / p
