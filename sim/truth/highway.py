"""highway-env truth source: gymnasium's highway, merge, roundabout and intersection scenes.

The environment is made headless (`render_mode=None`, SDL's dummy video driver) and seeded
through `reset(seed=...)`; after the reset the controlled vehicle is replaced by an IDM/MOBIL
driver so the ego drives itself and episodes do not end in crashes. We then step the road
directly (`road.act(); road.step(h)`) without computing observations or rewards, which is
what bounds the speed. The intersection scene's per-second spawning and clearing of vehicles
(done in its `step()`) is replayed at the same rate.

highway-env is 2D, has no vehicle ids and knows only 5 m x 2 m cars:
  * each vehicle gets a truth id on first sight, stored on the vehicle object itself (an
    `id()` map could hand a removed vehicle's id to a new one once Python reuses the address);
  * a seeded share of the other vehicles become trucks/vans/buses (`classes:`), resized in
    place (collisions and IDM see the new length), and z / height are synthesised per kind;
  * `placed:` vehicles are put at exact offsets from the ego for scripted encounters.
highway-env works in screen coordinates (y down); the world here is z-up right-handed, so
y and headings are mirrored: world (x, -y), yaw = -heading. Traffic then drives on the right
as it appears on screen.

Settings (the scenario's `source:` mapping):
    env:    highway-v0 | merge-v0 | roundabout-v0 | intersection-v0
    config: {highway-env config keys}, e.g. lanes_count, vehicles_count, vehicles_density
    simulation_frequency: 10.0  [Hz] road integration rate; ceil(dt * f) road steps per frame
    ego:    {speed: [m/s] initial (default: the env's), target_speed: [m/s] (default: the env's),
             lane_change: true, collisions: false}
            highway-env's IDM does not yield reliably at roundabout and intersection entries; a
            crash would freeze the ego for the rest of the run, so by default other vehicles
            pass through the ego (they still collide with each other).
    classes: {truck: {fraction: 0.1, length: 12.0, width: 2.5, height: 3.8}, van: {...},
             bus: {...}}
    placed: [{kind: car|van|truck|bus, lane: +-k lanes from the ego's (highway only; + is to the
             ego's right), dx: [m] ahead of the ego, speed: [m/s], target_speed: [m/s],
             lane_change: false}]
    clear_radius: 40.0  [m] random vehicles this close to the ego's x are removed when
             `placed:` is given (so the scripted encounter starts as written)
    lidar_height: 1.73  [m]
"""
from __future__ import annotations

import importlib
import math
import os
import warnings
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from sim.base.errors import ConfigError, UserError
from sim.base.frames import KIND_CODE, TruthFrame
from sim.base.geometry import wrap_angle

SOURCE_VERSION = "2"  # bump when the same settings + seed give other truth (2: velocity with slip)

ENVS = ("highway-v0", "merge-v0", "roundabout-v0", "intersection-v0")
# default sizes [m] (length, width, height) per kind; highway-env's own car is 5 x 2
SIZES = {"car": (5.0, 2.0, 1.5), "van": (5.5, 2.0, 2.4), "truck": (12.0, 2.5, 3.8),
         "bus": (12.0, 2.55, 3.1), "motorcycle": (2.2, 0.8, 1.4)}
_KEYS = ("env", "config", "simulation_frequency", "ego", "classes", "placed", "clear_radius",
         "lidar_height")


@dataclass(frozen=True)
class VehicleClass:
    kind: str
    fraction: float  # share of the env's other vehicles [0..1]
    length: float    # [m]
    width: float     # [m]
    height: float    # [m]


@dataclass(frozen=True)
class Placed:
    kind: str
    lane: int              # lanes from the ego's, + to its right
    dx: float              # [m] ahead of the ego
    speed: float | None    # [m/s] initial
    target_speed: float | None  # [m/s] IDM desired speed
    lane_change: bool


@dataclass(frozen=True)
class HighwaySettings:
    env: str
    config: tuple[tuple[str, object], ...]
    simulation_frequency: float  # [Hz]
    ego_speed: float | None  # [m/s] initial
    ego_target_speed: float | None  # [m/s]
    ego_lane_change: bool
    ego_collisions: bool
    classes: tuple[VehicleClass, ...]
    placed: tuple[Placed, ...]
    clear_radius: float          # [m]
    lidar_height: float          # [m]


# ----------------------------------------------------------------------------- settings

def _num(where, field, v, lo=None, gt=None, hi=None):
    ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
    ok = ok and (lo is None or v >= lo) and (gt is None or v > gt) and (hi is None or v <= hi)
    if not ok:
        bounds = " ".join(b for b in (lo is not None and f">= {lo}", gt is not None and f"> {gt}",
                                      hi is not None and f"<= {hi}") if b)
        raise ConfigError(where, field, f"a number {bounds}".strip(), v)
    return float(v)


def _map(where, field, v, known):
    if not isinstance(v, dict):
        raise ConfigError(where, field, "a mapping", v)
    for k in v:
        if k not in known:
            raise ConfigError(where, f"{field}.{k}", f"one of {', '.join(known)}", k)
    return v


def _bool(where, field, v):
    if not isinstance(v, bool):
        raise ConfigError(where, field, "true or false", v)
    return v


def _kind(where, field, v):
    if v not in SIZES:
        raise ConfigError(where, field, f"one of {', '.join(SIZES)}", v)
    return v


def parse_settings(settings: dict, where: str) -> HighwaySettings:
    s = _map(where, "source", settings, _KEYS)
    env = s.get("env", "highway-v0")
    if env not in ENVS:
        raise ConfigError(where, "source.env", f"one of {', '.join(ENVS)}", env)
    config = _map(
        where, "source.config", s.get("config", {}), tuple(map(str, s.get("config", {}) or {}))
    )
    ego = _map(
        where,
        "source.ego",
        s.get("ego", {}),
        ("speed", "target_speed", "lane_change", "collisions"),
    )
    classes = []
    for kind, c in _map(where, "source.classes", s.get("classes", {}), tuple(SIZES)).items():
        f = f"source.classes.{kind}"
        c = _map(where, f, c, ("fraction", "length", "width", "height"))
        L, W, H = SIZES[kind]
        classes.append(
            VehicleClass(
                kind,
                _num(where, f + ".fraction", c.get("fraction", 0.0), lo=0, hi=1),
                _num(where, f + ".length", c.get("length", L), gt=0),
                _num(where, f + ".width", c.get("width", W), gt=0),
                _num(where, f + ".height", c.get("height", H), gt=0),
            )
        )
    if sum(c.fraction for c in classes) > 1.0 + 1e-9:
        raise ConfigError(where, "source.classes", "fractions summing to at most 1",
                          sum(c.fraction for c in classes))
    placed_raw = s.get("placed", [])
    if not isinstance(placed_raw, list):
        raise ConfigError(
            where, "source.placed", "a list of vehicles placed around the ego", placed_raw
        )
    if placed_raw and env != "highway-v0":
        raise ConfigError(where, "source.placed", "placed vehicles only with env highway-v0", env)
    placed = []
    for i, p in enumerate(placed_raw):
        f = f"source.placed[{i}]"
        p = _map(where, f, p, ("kind", "lane", "dx", "speed", "target_speed", "lane_change"))
        lane = p.get("lane", 0)
        if not isinstance(lane, int) or isinstance(lane, bool):
            raise ConfigError(
                where, f + ".lane", "an integer lane offset from the ego's lane", lane
            )
        if "dx" not in p:
            raise ConfigError(
                where, f + ".dx", "a distance ahead of the ego [m] (negative: behind)"
            )

        def opt(k, f=f, p=p):
            return _num(where, f"{f}.{k}", p[k], lo=0) if p.get(k) is not None else None

        placed.append(Placed(_kind(where, f + ".kind", p.get("kind", "car")), lane,
                             _num(where, f + ".dx", p["dx"]), opt("speed"), opt("target_speed"),
                             _bool(where, f + ".lane_change", p.get("lane_change", False))))
    return HighwaySettings(
        env=env,
        config=tuple(config.items()),
        simulation_frequency=_num(where, "source.simulation_frequency",
                                  s.get("simulation_frequency", 10.0), gt=0),
        ego_speed=(_num(where, "source.ego.speed", ego["speed"], lo=0)
                   if ego.get("speed") is not None else None),
        ego_target_speed=(_num(where, "source.ego.target_speed", ego["target_speed"], lo=0)
                          if ego.get("target_speed") is not None else None),
        ego_lane_change=_bool(where, "source.ego.lane_change", ego.get("lane_change", True)),
        ego_collisions=_bool(where, "source.ego.collisions", ego.get("collisions", False)),
        classes=tuple(classes),
        placed=tuple(placed),
        clear_radius=_num(where, "source.clear_radius", s.get("clear_radius", 40.0), lo=0),
        lidar_height=_num(where, "source.lidar_height", s.get("lidar_height", 1.73), lo=0),
    )


# ----------------------------------------------------------------------------- the source

def _import_highway_env():
    # headless: pygame must never open a window, and its banner is noise in a CLI
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    # optional: gymnasium, highway_env (the testbed extra)
    import gymnasium
    import highway_env  # noqa: F401  (registers the envs)

    return gymnasium


class HighwaySource:
    name = "highway"

    def __init__(self, s: HighwaySettings, *, where: str, seed: int, dt: float, n_frames: int):
        self.s, self.where, self.seed, self.dt, self.n_frames = s, where, seed, dt, n_frames
        from importlib.metadata import version  # start-up: loads importlib.metadata

        self.version = f"{SOURCE_VERSION}+highway-env{version('highway-env')}"
        self.occluders: list[np.ndarray] = []  # highway-env has no buildings
        self.substeps = max(1, math.ceil(dt * s.simulation_frequency - 1e-9))

    def resolved_settings(self) -> dict:
        """The settings with every default filled in."""
        s = self.s
        return {
            "env": s.env,
            "config": dict(s.config),
            "simulation_frequency": s.simulation_frequency,
            "ego": {
                "speed": s.ego_speed,
                "target_speed": s.ego_target_speed,
                "lane_change": s.ego_lane_change,
                "collisions": s.ego_collisions,
            },
            "classes": {
                c.kind: {
                    "fraction": c.fraction,
                    "length": c.length,
                    "width": c.width,
                    "height": c.height,
                }
                for c in s.classes
            },
            "placed": [dict(p.__dict__) for p in s.placed],
            "clear_radius": s.clear_radius,
            "lidar_height": s.lidar_height,
        }

    def frames(self) -> Iterator[TruthFrame]:
        env = self._make_env()
        try:
            u = env.unwrapped
            # one generator for our choices (classes), apart from the env's own np_random
            self._rng = np.random.default_rng(np.random.SeedSequence(self.seed).spawn(1)[0])
            self._next_id = 1
            self._ego = self._replace_ego(u)
            if self.s.placed:
                self._place(u)
            h = self.dt / self.substeps
            spawn_every = self._spawn_period(u)
            for k in range(self.n_frames):
                if k:
                    for _ in range(self.substeps):
                        u.road.act()
                        u.road.step(h)
                    if spawn_every and k % spawn_every == 0:
                        u._clear_vehicles()
                        u._spawn_vehicle(spawn_probability=u.config["spawn_probability"])
                yield self._frame(u, k)
        finally:
            env.close()

    # -- setup ---------------------------------------------------------------------
    def _make_env(self):
        gym = _import_highway_env()
        config = dict(self.s.config)
        cls = gym.spec(self.s.env).entry_point
        cls = _class_from_path(cls) if isinstance(cls, str) else cls
        known = cls.default_config()
        for key in config:
            if key not in known:
                raise ConfigError(self.where, f"source.config.{key}",
                                  f"a {self.s.env} config key ({', '.join(sorted(known))})", key)
        # highway-env wants an integer rate (the intersection scene warms up with it)
        config.setdefault("simulation_frequency", max(1, round(self.s.simulation_frequency)))
        try:
            with warnings.catch_warnings():  # "-v0 is out of date": we pin these scenes on purpose
                warnings.simplefilter("ignore", DeprecationWarning)
                env = gym.make(self.s.env, render_mode=None, config=config)
            env.reset(seed=self.seed % 2**32)
        except Exception as e:  # a bad config value surfaces here, deep inside highway-env
            raise UserError(
                f"{self.where}: highway-env {self.s.env} failed to start: {e!r}"
            ) from e
        return env

    def _replace_ego(self, u):
        """Swap the agent-controlled vehicle for an IDM/MOBIL driver in the same state."""
        # optional: highway_env (the testbed extra)
        from highway_env.vehicle.behavior import IDMVehicle

        old = u.vehicle
        ego = IDMVehicle.create_from(old)
        ego.target_speed = (
            self.s.ego_target_speed if self.s.ego_target_speed is not None else old.target_speed
        )
        ego.enable_lane_change = self.s.ego_lane_change
        ego.collidable = self.s.ego_collisions
        if self.s.ego_speed is not None:
            ego.speed = self.s.ego_speed
        if getattr(old, "route", None):
            ego.route = list(old.route)
        u.road.vehicles[u.road.vehicles.index(old)] = ego
        u.controlled_vehicles = [ego]
        if hasattr(u, "observation_type") and hasattr(u.observation_type, "observer_vehicle"):
            u.observation_type.observer_vehicle = ego
        return ego

    def _place(self, u):
        # optional: highway_env (the testbed extra)
        from highway_env.vehicle.behavior import IDMVehicle

        road, ego = u.road, self._ego
        _, _, lane0 = ego.lane_index
        x0 = ego.position[0]
        road.vehicles = [v for v in road.vehicles
                         if v is ego or abs(v.position[0] - x0) > self.s.clear_radius]
        n_lanes = len(road.network.graph[ego.lane_index[0]][ego.lane_index[1]])
        for i, p in enumerate(self.s.placed):
            lane = lane0 + p.lane
            if not 0 <= lane < n_lanes:
                raise ConfigError(self.where, f"source.placed[{i}].lane",
                                  f"a lane offset keeping within the road's {n_lanes} lanes "
                                  f"(the ego is in lane {lane0})", p.lane)
            index = (ego.lane_index[0], ego.lane_index[1], lane)
            long = road.network.get_lane(index).local_coordinates(ego.position)[0] + p.dx
            v = IDMVehicle.make_on_lane(
                road, index, long, speed=p.speed if p.speed is not None else ego.speed
            )
            v.target_speed = p.target_speed if p.target_speed is not None else v.speed
            v.enable_lane_change = p.lane_change
            self._set_kind(v, p.kind, *SIZES[p.kind])
            road.vehicles.append(v)

    def _spawn_period(self, u) -> int:
        """Frames between the intersection scene's spawn/clear calls (once per policy step)."""
        if not hasattr(u, "_spawn_vehicle") or not hasattr(u, "_clear_vehicles"):
            return 0
        return max(1, round(1.0 / (u.config["policy_frequency"] * self.dt)))

    # -- identity and class of each vehicle ------------------------------------------
    def _set_kind(self, v, kind: str, length: float, width: float, height: float) -> None:
        # instance attributes shadow highway-env's class constants, so collision checks,
        # lane-change gaps and the IDM see the real size
        v.LENGTH, v.WIDTH = length, width
        v.diagonal = math.hypot(length, width)
        v._robmot = (self._next_id, KIND_CODE[kind], length, width, height)
        self._next_id += 1

    def _first_sight(self, v) -> None:
        u = float(self._rng.uniform())
        acc = 0.0
        for c in self.s.classes:
            acc += c.fraction
            if u < acc:
                return self._set_kind(v, c.kind, c.length, c.width, c.height)
        self._set_kind(
            v, "car", v.LENGTH, v.WIDTH, SIZES["car"][2]
        )  # highway-env's own 5 x 2 m car

    def _frame(self, u, k: int) -> TruthFrame:
        others = [v for v in u.road.vehicles if v is not self._ego]
        for v in others:
            if not hasattr(v, "_robmot"):
                self._first_sight(v)
        n = len(others)
        st = np.array([v._robmot for v in others], dtype=np.float64).reshape(n, 5)
        pos = np.array([v.position for v in others], dtype=np.float64).reshape(n, 2)
        heading = np.fromiter((v.heading for v in others), np.float64, n)
        speed = np.fromiter((v.speed for v in others), np.float64, n)
        # the box moves along heading + slip angle beta (bicycle model); highway-env's own
        # `velocity` leaves beta out, which is wrong by metres per second mid lane change
        steer = np.fromiter(
            (
                v.action.get("steering", 0.0)
                if isinstance(getattr(v, "action", None), dict)
                else 0.0
                for v in others
            ),
            np.float64,
            n,
        )
        course = heading + np.arctan(0.5 * np.tan(steer))
        vel = speed[:, None] * np.column_stack([np.cos(course), np.sin(course)])
        xyz = np.column_stack([pos[:, 0], -pos[:, 1], st[:, 4] / 2])  # mirror y (screen -> world)
        vel[:, 1] *= -1
        return TruthFrame(
            frame=k, t=k * self.dt,
            ids=st[:, 0].astype(np.int64), xyz=xyz, lwh=st[:, 2:5].copy(),
            yaw=wrap_angle(-heading), velocity=vel, kind=st[:, 1].astype(np.int8),
            ego_pose=self._ego_pose(),
        )

    def _ego_pose(self) -> np.ndarray:
        e = self._ego
        yaw = wrap_angle(-float(e.heading))
        c, s = math.cos(yaw), math.sin(yaw)
        T = np.eye(4)
        T[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
        T[:3, 3] = (e.position[0], -e.position[1], self.s.lidar_height)
        return T


def _class_from_path(path: str):
    mod, name = path.split(":")
    return getattr(importlib.import_module(mod), name)


def make_source(
    settings: dict, *, where: str, seed: int, dt: float, n_frames: int
) -> HighwaySource:
    s = parse_settings(settings, where)
    if not (isinstance(dt, (int, float)) and dt > 0):
        raise ConfigError(where, "dt", "a positive step length [s]", dt)
    return HighwaySource(s, where=where, seed=int(seed), dt=float(dt), n_frames=int(n_frames))
