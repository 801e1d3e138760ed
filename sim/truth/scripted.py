"""The built-in scripted kinematic truth source: no simulator needed, numpy only.

Every vehicle (and the ego) follows a *reference path* — a polyline of waypoints, or a straight
lane from a start point along a heading — at arc length s(t), shifted sideways by a lateral
offset d(t) (+ left of the direction of travel):

    position(t) = path(s(t)) + d(t) · n(s),   n = the path tangent turned +90°
    velocity(t) = ṡ(t) · u(s) + ḋ(t) · n(s)   heading = atan2(velocity), the direction of motion

s(t) is piecewise constant-acceleration: start `speed`, `accel` until `max_speed` (or until a
stand when braking), and `stops` (brake at `decel` to a stand, `wait`, drive off at `accel` back
to the previous speed). A lane change moves d by `offset` over `duration` seconds along the
minimum-jerk quintic 10u³ − 15u⁴ + 6u⁵ (zero lateral speed and acceleration at both ends).
Event times are scenario times [s]; a vehicle exists from `spawn` to `despawn` (or until it
runs off the end of its path with `at_end: leave`), and its motion starts at `spawn`.

The ego is driven the same way and is not among the truth vehicles; its pose is LiDAR→world
with the LiDAR above the ego's centre at `lidar_height` (KITTI's 1.73 m), x forward.

An optional `traffic:` block adds n random vehicles on lanes, seeded by the source seed: one
speed per lane (a platoon, so vehicles on a lane never drive through each other), random kinds
and bumper gaps.
"""
from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from sim.base.errors import ConfigError
from sim.base.fields import REQUIRED, Fields
from sim.base.frames import KIND_CODE, KINDS, TruthFrame
from sim.base.geometry import wrap_angle

VERSION = "1"

# Per-kind default box size (length, width, height) [m] and KITTI label type.
KIND_DEFAULTS: dict[str, tuple[tuple[float, float, float], str]] = {
    "car":        ((4.5, 1.8, 1.5), "Car"),
    "parked":     ((4.5, 1.8, 1.5), "Car"),     # a car standing at the kerb
    "van":        ((5.0, 2.0, 2.0), "Van"),
    "truck":      ((12.0, 2.5, 3.6), "Truck"),
    "bus":        ((12.0, 2.55, 3.2), "Tram"),  # KITTI has no bus class; Tram is its long vehicle
    "motorcycle": ((2.2, 0.8, 1.5), "Misc"),
    # occluders only: never detected, never evaluated
    "pedestrian": ((0.8, 0.6, 1.75), "Pedestrian"),
    "cyclist":    ((1.8, 0.6, 1.7), "Cyclist"),
    "other":      ((2.5, 1.2, 1.5), "Misc"),
}
assert set(KIND_DEFAULTS) == set(KINDS)

LIDAR_HEIGHT = 1.73   # [m] KITTI's Velodyne above the ground
MAX_SPEED = 300.0     # [m/s] no road vehicle is faster (keeps every position within the
                      # KITTI writer's bound over the longest scenario)
_MOVING = 1e-3        # [m/s] below this the heading is the path tangent, not atan2(velocity)

_MOTION_KEYS = ("path", "start", "heading_deg", "length", "s0", "offset", "speed", "accel",
                "max_speed", "at_end", "stops", "lane_changes")
_ACTOR_KEYS = ("id", "kind", "size", "z", "spawn", "despawn") + _MOTION_KEYS
_EGO_KEYS = _MOTION_KEYS + ("z", "lidar_height")
_TRAFFIC_KEYS = ("n", "lanes", "speed", "kinds", "gap", "id_start")
_LANE_KEYS = ("path", "start", "heading_deg", "length", "speed")


# --------------------------------------------------------------------------------------------
# configuration
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Stop:
    t: float                    # [s] braking starts (scenario time)
    decel: float                # [m/s²] braking deceleration, > 0
    wait: float                 # [s] standing still
    accel: float                # [m/s²] driving off, > 0
    resume_speed: float | None  # [m/s] speed to drive off to; None: the speed before braking


@dataclass(frozen=True)
class LaneChange:
    t: float         # [s] start (scenario time)
    offset: float    # [m] lateral shift, + to the left of the direction of travel
    duration: float  # [s] > 0


@dataclass(frozen=True, eq=False)
class Motion:
    path: np.ndarray        # (K,2) reference polyline, world [m]
    at_end: str             # leave | stop | extend, past the last waypoint
    s0: float               # [m] initial arc length along the path
    offset: float           # [m] initial lateral offset, + left
    speed: float            # [m/s] initial speed along the path
    accel: float            # [m/s²] initial acceleration (until max_speed, or a stand if < 0)
    max_speed: float        # [m/s] cap for accel > 0
    stops: tuple[Stop, ...]
    lane_changes: tuple[LaneChange, ...]


@dataclass(frozen=True, eq=False)
class Actor:
    id: int
    kind: str
    lwh: tuple[float, float, float]   # [m]
    z: float                          # [m] ground height under the vehicle
    spawn: float                      # [s] appears (and starts moving)
    despawn: float | None             # [s] leaves; None: stays (unless it leaves its path)
    motion: Motion


@dataclass(frozen=True, eq=False)
class Ego:
    motion: Motion
    z: float               # [m] ground height
    lidar_height: float    # [m] LiDAR above the ground


def _motion(f: Fields, *, default_at_end_path: str, ego: bool) -> Motion:
    """Read a path/lane + speed profile + events from one actor's (or the ego's) mapping."""
    if f.has("path") and f.has("start"):
        raise f.error("start", "either 'path' or 'start' (+ heading_deg), not both")
    if f.has("path"):
        for k in ("heading_deg", "length"):
            if f.has(k):
                raise f.error(k, "no value: it only goes with 'start' (the path sets the heading)")
        path = f.points("path", min_len=2)
        if np.any(np.hypot(*np.diff(path, axis=0).T) < 1e-6):
            raise f.error("path", "waypoints without repeated consecutive points")
        at_end_default = default_at_end_path
    else:
        start = f.vector("start", 2, default=[0.0, 0.0] if ego else REQUIRED)
        h = np.deg2rad(f.number("heading_deg", 0.0))
        length = f.number("length", None, gt=0)
        u = np.array([np.cos(h), np.sin(h)])
        path = np.stack([start, start + (length if length is not None else 1.0) * u])
        at_end_default = default_at_end_path if length is not None else "extend"
    choices = ("stop", "extend") if ego else ("leave", "stop", "extend")
    speed = f.number("speed", 0.0, lo=0, hi=MAX_SPEED)
    m = Motion(path=path, at_end=f.string("at_end", at_end_default, choices),
               s0=f.number("s0", 0.0, lo=0), offset=f.number("offset", 0.0),
               speed=speed, accel=f.number("accel", 0.0),
               max_speed=f.number("max_speed", max(speed, 70.0), gt=0, hi=MAX_SPEED),
               stops=_stops(f), lane_changes=_lane_changes(f))
    if m.speed > m.max_speed:
        raise f.error("max_speed", f"a number >= speed ({m.speed})", m.max_speed)
    return m


def _stops(f: Fields) -> tuple[Stop, ...]:
    out, t_free = [], -np.inf
    for i, item in enumerate(f.items("stops", [])):
        g = Fields(
            item, f.where, f.name(f"stops[{i}]"), ("t", "decel", "wait", "accel", "resume_speed")
        )
        s = Stop(t=g.number("t", lo=0), decel=g.number("decel", 3.0, gt=0),
                 wait=g.number("wait", 0.0, lo=0), accel=g.number("accel", 1.5, gt=0),
                 resume_speed=g.number("resume_speed", None, lo=0, hi=MAX_SPEED))
        if s.t < t_free:
            raise g.error("t", f"a time after the previous stop's braking start ({t_free} s), "
                               "stops in time order")
        t_free = s.t
        out.append(s)
    return tuple(out)


def _lane_changes(f: Fields) -> tuple[LaneChange, ...]:
    out = []
    for i, item in enumerate(f.items("lane_changes", [])):
        g = Fields(item, f.where, f.name(f"lane_changes[{i}]"), ("t", "offset", "duration"))
        out.append(LaneChange(t=g.number("t", lo=0), offset=g.number("offset"),
                              duration=g.number("duration", 4.0, gt=0)))
    return tuple(out)


def _kind_and_size(f: Fields, kind_default="car"):
    kind = f.string("kind", kind_default, KINDS)
    size = f.vector("size", 3, None, positive=True)
    lwh = tuple(float(x) for x in (size if size is not None else KIND_DEFAULTS[kind][0]))
    return kind, lwh


def _actor(item, where: str, path: str, auto_id: int) -> Actor:
    f = Fields(item, where, path, _ACTOR_KEYS)
    kind, lwh = _kind_and_size(f)
    aid = f.number("id", auto_id, lo=0, integer=True)
    spawn = f.number("spawn", 0.0, lo=0)
    despawn = f.number("despawn", None, lo=0)
    if despawn is not None and despawn <= spawn:
        raise f.error("despawn", f"a time after spawn ({spawn} s)", despawn)
    motion = _motion(f, default_at_end_path="leave", ego=False)
    for name, events in (("stops", motion.stops), ("lane_changes", motion.lane_changes)):
        for i, e in enumerate(events):
            if e.t < spawn:
                raise ConfigError(
                    where, f"{path}.{name}[{i}].t", f"a time >= spawn ({spawn} s)", e.t
                )
    return Actor(id=aid, kind=kind, lwh=lwh, z=f.number("z", 0.0), spawn=spawn,
                 despawn=despawn, motion=motion)


def _ego(item, where: str) -> Ego:
    f = Fields(item, where, "source.ego", _EGO_KEYS)
    return Ego(motion=_motion(f, default_at_end_path="stop", ego=True), z=f.number("z", 0.0),
               lidar_height=f.number("lidar_height", LIDAR_HEIGHT, gt=0))


# --------------------------------------------------------------------------------------------
# random traffic
# --------------------------------------------------------------------------------------------
def _traffic(item, where: str, seed: int, id_start: int) -> list[Actor]:
    f = Fields(item, where, "source.traffic", _TRAFFIC_KEYS)
    n = f.number("n", lo=0, integer=True)
    speed_all = f.range2("speed", [8.0, 14.0], lo=0, hi=MAX_SPEED)
    gap = f.range2("gap", [5.0, 25.0], lo=0)
    kinds = f.mapping("kinds", {"car": 0.8, "van": 0.1, "truck": 0.05, "bus": 0.05})
    for k, w in kinds.items():
        if k not in KINDS or not _num(w) or w < 0:
            raise f.error(f"kinds.{k}", f"a kind in {list(KINDS)} with a weight >= 0", w)
    weights = np.array(list(kinds.values()), dtype=np.float64)
    if not weights.sum() > 0:
        raise f.error("kinds", "at least one positive weight", kinds)
    lanes_raw = f.items("lanes")
    if not lanes_raw:
        raise f.error("lanes", "at least one lane")
    first_id = f.number("id_start", id_start, lo=0, integer=True)
    rng = np.random.default_rng(seed)
    kind_names = list(kinds)
    actors: list[Actor] = []
    per_lane = [n // len(lanes_raw) + (i < n % len(lanes_raw)) for i in range(len(lanes_raw))]
    for li, (lane_raw, count) in enumerate(zip(lanes_raw, per_lane, strict=False)):
        g = Fields(lane_raw, where, f"source.traffic.lanes[{li}]", _LANE_KEYS)
        lo, hi = g.range2("speed", list(speed_all), lo=0, hi=MAX_SPEED)
        lane = _motion(Fields({k: v for k, v in lane_raw.items() if k != "speed"}, where,
                              g.path, _LANE_KEYS), default_at_end_path="leave", ego=False)
        if lane.at_end == "extend":
            raise g.error("length", "a lane length [m] (random traffic is placed along it)")
        lane_len = float(np.hypot(*np.diff(lane.path, axis=0).T).sum())
        v = float(rng.uniform(lo, hi))
        picks = rng.choice(len(kind_names), size=count, p=weights / weights.sum())
        gaps = rng.uniform(gap[0], gap[1], size=count)
        s = float(rng.uniform(0.0, gap[1]))
        for j in range(count):
            kind = kind_names[picks[j]]
            lwh = KIND_DEFAULTS[kind][0]
            s_centre = float(s + lwh[0] / 2)
            if s_centre > lane_len:
                raise f.error(
                    "n",
                    f"fewer vehicles or longer lanes (lanes[{li}], {lane_len:.0f} m, "
                    f"holds {j} of its {count})",
                    n,
                )
            actors.append(
                Actor(
                    id=first_id + len(actors),
                    kind=kind,
                    lwh=lwh,
                    z=0.0,
                    spawn=0.0,
                    despawn=None,
                    motion=Motion(
                        path=lane.path,
                        at_end=lane.at_end,
                        s0=s_centre,
                        offset=0.0,
                        speed=v,
                        accel=0.0,
                        max_speed=max(v, 1.0),
                        stops=(),
                        lane_changes=(),
                    ),
                )
            )
            s = s_centre + lwh[0] / 2 + gaps[j]
    return actors


def _num(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


# --------------------------------------------------------------------------------------------
# kinematics (vectorised over frames)
# --------------------------------------------------------------------------------------------
def _speed_segments(m: Motion, t0: float):
    """Piecewise constant-acceleration speed profile from t0: arrays (T, V, A) of segment
    start times [s], start speeds [m/s] and accelerations [m/s²]; the last runs forever."""
    T, V, A = [], [], []
    state = [t0, m.speed]                     # current time [s], speed [m/s]

    def seg(a, duration):
        t, v = state
        T.append(t), V.append(v), A.append(a)
        state[:] = [t + duration, max(v + a * duration, 0.0)]

    def drive(until, a, v_lim):
        # accelerate at `a` towards v_lim, then hold v_lim, until time `until`
        t, v = state
        if a != 0 and (v_lim - v) * a > 0:
            reach = (v_lim - v) / a
            if t + reach >= until:
                seg(a, until - t)
                return
            seg(a, reach)
            state[1] = v_lim
        seg(0.0, until - state[0])

    a, v_lim = m.accel, (m.max_speed if m.accel > 0 else 0.0)
    for stop in m.stops:
        drive(max(stop.t, state[0]), a, v_lim)
        v_before = state[1]
        seg(-stop.decel, v_before / stop.decel)
        state[1] = 0.0
        seg(0.0, stop.wait)
        a, v_lim = stop.accel, (stop.resume_speed if stop.resume_speed is not None else v_before)
    drive(np.inf, a, v_lim)
    return np.array(T), np.array(V), np.array(A)


def _longitudinal(m: Motion, t0: float, ts: np.ndarray):
    """Arc length s [m] and speed ṡ [m/s] at times ts (ts >= t0)."""
    T, V, A = _speed_segments(m, t0)
    dT = np.diff(T)
    S = m.s0 + np.concatenate([[0.0], np.cumsum(V[:-1] * dT + 0.5 * A[:-1] * dT**2)])
    k = np.clip(np.searchsorted(T, ts, side="right") - 1, 0, len(T) - 1)
    tau = ts - T[k]
    return S[k] + V[k] * tau + 0.5 * A[k] * tau**2, np.maximum(V[k] + A[k] * tau, 0.0)


def _lateral(m: Motion, ts: np.ndarray):
    """Lateral offset d [m] and its rate ḋ [m/s]: quintic minimum-jerk lane changes."""
    d = np.full_like(ts, m.offset)
    dd = np.zeros_like(ts)
    for lc in m.lane_changes:
        u = np.clip((ts - lc.t) / lc.duration, 0.0, 1.0)
        d += lc.offset * (10 * u**3 - 15 * u**4 + 6 * u**5)
        dd += lc.offset / lc.duration * (30 * u**2 - 60 * u**3 + 30 * u**4)
    return d, dd


def _trajectory(m: Motion, t0: float, ts: np.ndarray):
    """xy (F,2), velocity (F,2), yaw (F,), on_path (F,) bool, for times ts >= t0."""
    P = m.path
    seg = np.diff(P, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    U = seg / seg_len[:, None]
    L = np.concatenate([[0.0], np.cumsum(seg_len)])
    s, sd = _longitudinal(m, t0, ts)
    on_path = s <= L[-1] + 1e-9
    if m.at_end == "stop":
        sd = np.where(on_path, sd, 0.0)
        s = np.minimum(s, L[-1])
    i = np.clip(np.searchsorted(L, s, side="right") - 1, 0, len(seg) - 1)
    u = U[i]
    n = np.stack([-u[:, 1], u[:, 0]], axis=1)   # u turned +90°: left of travel
    d, dd = _lateral(m, ts)
    xy = P[i] + (s - L[i])[:, None] * u + d[:, None] * n
    vel = sd[:, None] * u + dd[:, None] * n
    moving = np.hypot(vel[:, 0], vel[:, 1]) > _MOVING
    yaw = np.where(moving, np.arctan2(vel[:, 1], vel[:, 0]), np.arctan2(u[:, 1], u[:, 0]))
    return xy, vel, yaw, on_path


# --------------------------------------------------------------------------------------------
# the source
# --------------------------------------------------------------------------------------------
class ScriptedSource:
    """TruthSource over scripted actors; all frames are computed up front (cheap)."""

    name = "scripted"
    version = VERSION

    def __init__(self, actors: list[Actor], ego: Ego, *, dt: float, n_frames: int):
        self.actors = sorted(actors, key=lambda a: a.id)
        self.ego = ego
        self.dt, self.n_frames = dt, n_frames
        self.occluders: list[np.ndarray] = []

    def frames(self) -> Iterator[TruthFrame]:
        ts = np.arange(self.n_frames) * self.dt
        poses = self.ego_poses(ts)
        A = len(self.actors)
        alive = np.zeros((A, len(ts)), dtype=bool)
        xy = np.zeros((A, len(ts), 2))
        vel = np.zeros((A, len(ts), 2))
        yaw = np.zeros((A, len(ts)))
        for a, actor in enumerate(self.actors):
            exists = ts >= actor.spawn - 1e-9
            if actor.despawn is not None:
                exists &= ts < actor.despawn - 1e-9
            if not exists.any():
                continue
            t_in = np.where(exists, ts, actor.spawn)
            p, v, h, on_path = _trajectory(actor.motion, actor.spawn, t_in)
            alive[a] = exists & (on_path | (actor.motion.at_end != "leave"))
            xy[a], vel[a], yaw[a] = p, v, h
        ids = np.array([a.id for a in self.actors], dtype=np.int64)
        lwh = np.array([a.lwh for a in self.actors], dtype=np.float64).reshape(A, 3)
        z = np.array([a.z + a.lwh[2] / 2 for a in self.actors], dtype=np.float64)
        kind = np.array([KIND_CODE[a.kind] for a in self.actors], dtype=np.int8)
        for f, t in enumerate(ts):
            k = alive[:, f]
            yield TruthFrame(frame=f, t=float(t), ids=ids[k],
                             xyz=np.column_stack([xy[k, f], z[k]]), lwh=lwh[k],
                             yaw=wrap_angle(yaw[k, f]), velocity=vel[k, f].copy(), kind=kind[k],
                             ego_pose=poses[f])

    def ego_poses(self, ts: np.ndarray) -> np.ndarray:
        """(F,4,4) LiDAR→world: LiDAR above the ego centre, x forward along its heading."""
        xy, _, yaw, _ = _trajectory(self.ego.motion, 0.0, ts)
        c, s = np.cos(yaw), np.sin(yaw)
        poses = np.zeros((len(ts), 4, 4))
        poses[:, 0, 0], poses[:, 0, 1], poses[:, 1, 0], poses[:, 1, 1] = c, -s, s, c
        poses[:, 2, 2] = poses[:, 3, 3] = 1.0
        poses[:, :2, 3] = xy
        poses[:, 2, 3] = self.ego.z + self.ego.lidar_height
        return poses

    def resolved_settings(self) -> dict:
        """Every actor with every parameter (defaults and generated traffic included)."""
        return {"ego": {**_motion_dict(self.ego.motion), "z": self.ego.z,
                        "lidar_height": self.ego.lidar_height},
                "actors": [{"id": a.id, "kind": a.kind, "size": list(a.lwh), "z": a.z,
                            "spawn": a.spawn, "despawn": a.despawn, **_motion_dict(a.motion)}
                           for a in self.actors]}


def _motion_dict(m: Motion) -> dict:
    return {"path": m.path.tolist(), "at_end": m.at_end, "s0": m.s0, "offset": m.offset,
            "speed": m.speed, "accel": m.accel, "max_speed": m.max_speed,
            "stops": [vars(s) for s in m.stops], "lane_changes": [vars(c) for c in m.lane_changes]}


def make_source(
    settings: dict, *, where: str, seed: int, dt: float, n_frames: int
) -> ScriptedSource:
    """Factory registered as "scripted" (sim/truth/base.py). Validates `settings` fully."""
    f = Fields(settings, where, "source", ("ego", "actors", "traffic"))
    ego = _ego(f.raw("ego", {}), where)
    actors = [_actor(item, where, f"source.actors[{i}]", i + 1)
              for i, item in enumerate(f.items("actors", []))]
    seen: dict[int, int] = {}
    for i, a in enumerate(actors):
        if a.id in seen:
            raise ConfigError(where, f"source.actors[{i}].id",
                              f"an id not used by source.actors[{seen[a.id]}]", a.id)
        seen[a.id] = i
    if f.has("traffic"):
        id_start = max(seen, default=0) + 1
        traffic = _traffic(f.raw("traffic"), where, seed, id_start)
        clash = seen.keys() & {a.id for a in traffic}
        if clash:
            raise ConfigError(
                where,
                "source.traffic.id_start",
                f"ids that do not clash with source.actors (clash: {sorted(clash)[:5]})",
            )
        actors += traffic
    return ScriptedSource(actors, ego, dt=dt, n_frames=n_frames)
