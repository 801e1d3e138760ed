"""SUMO truth source: microscopic traffic run in process through libsumo.

The network is built at run time by SUMO's own `netconvert` from small committed plain-XML
inputs (nodes, edges, optional connections/types) and cached under `sumo_net/` of the
testbed's cache folder (`$ROBMOT_CACHE`, else `$XDG_CACHE_HOME/robmot` or `~/.cache/robmot`),
keyed by a hash of the inputs and the SUMO version.
Routes, flows, vehicle types, parked vehicles (stops with parking="true") and building
polygons (type="building") come from the scenario's route and additional files. The ego is
one SUMO vehicle on a route; it is not among the truth vehicles.

Conversions (SUMO -> truth):
    SUMO reports the FRONT-BUMPER centre and an angle in degrees clockwise from north.
    yaw    = radians(90 - angle)                         CCW from +x
    centre = front - (length / 2) * (cos yaw, sin yaw)
    z      = ground z at the bumper + height / 2
A vehicle stopped with parking="true" sits beside the road (SUMO moves it off the lane) and
is reported with kind "parked" while it is parked.

Settings (the scenario's `source:` mapping; paths relative to the scenario file):
    network:   {nodes: *.nod.xml, edges: *.edg.xml, connections: *.con.xml, types: *.typ.xml,
                options: [extra netconvert options]}
    routes:    [*.rou.xml, ...]       vTypes, routes, flows, vehicles (the ego among them)
    additional: [*.add.xml / *.poly.xml, ...]   buildings, parking areas, traffic lights
    ego:       SUMO id of the ego vehicle
    warmup:    10.0   [s] simulated before frame 0 (frame 0 is the first step at or after
               warmup with the ego in the network)
    lidar_height: 1.73  [m] LiDAR above the ego's ground point
    kinds:     {vType id: car|van|truck|bus|motorcycle}  overrides the vClass mapping
    occluder_types: [building]   polygon types handed to the sensor as occluders
    sumo_options: [extra sumo command-line options]
"""
from __future__ import annotations

import hashlib
import math
import os
import subprocess
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.base.errors import ConfigError, UserError
from sim.base.frames import KIND_CODE, KINDS, TruthFrame
from sim.base.geometry import wrap_angle
from sim.base.paths import cache_root  # noqa: F401  (sim.truth.sumo.cache_root: re-exported)

SOURCE_VERSION = "2"  # bump when the same settings + seed give other truth (2: rows by id)

# SUMO vehicle class -> truth kind
VCLASS_KIND = {
    "passenger": "car", "private": "car", "taxi": "car", "evehicle": "car",
    "emergency": "van", "authority": "car", "army": "truck", "vip": "car",
    "delivery": "van", "truck": "truck", "trailer": "truck",
    "bus": "bus", "coach": "bus",
    "motorcycle": "motorcycle", "moped": "motorcycle",
}
_STOP_PARKING = 2  # bit of VAR_STOPSTATE: stopped with parking="true"
_ACTIVE = None     # the one SumoSource whose simulation is open (libsumo allows one per process)

_KEYS = ("network", "routes", "additional", "ego", "warmup", "lidar_height", "kinds",
         "occluder_types", "sumo_options")
_NET_KEYS = ("nodes", "edges", "connections", "types", "options")


@dataclass(frozen=True)
class SumoSettings:
    nodes: Path
    edges: Path
    connections: Path | None
    types: Path | None
    netconvert_options: tuple[str, ...]
    routes: tuple[Path, ...]
    additional: tuple[Path, ...]
    ego: str
    warmup: float              # [s]
    lidar_height: float        # [m]
    kinds: tuple[tuple[str, str], ...]   # (vType id, kind) overrides
    occluder_types: tuple[str, ...]
    sumo_options: tuple[str, ...]


# ----------------------------------------------------------------------------- settings

def _path(where: str, field: str, value) -> Path:
    if not isinstance(value, str) or not value:
        raise ConfigError(where, field, "a file path relative to the scenario file", value)
    p = Path(value)
    if not p.is_absolute():
        p = Path(where).parent / p
    if not p.is_file():
        raise ConfigError(where, field, f"an existing file ({p} not found)", value)
    return p


def _paths(where: str, field: str, value) -> tuple[Path, ...]:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list):
        raise ConfigError(where, field, "a list of file paths", value)
    return tuple(_path(where, f"{field}[{i}]", v) for i, v in enumerate(value))


def _strings(where: str, field: str, value) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(v, (str, int, float)) for v in value):
        raise ConfigError(where, field, "a list of strings", value)
    return tuple(str(v) for v in value)


def _number(where: str, field: str, value, lo: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= lo:
        raise ConfigError(where, field, f"a number >= {lo}", value)
    return float(value)


def parse_settings(settings: dict, where: str) -> SumoSettings:
    if not isinstance(settings, dict):
        raise ConfigError(where, "source", "a mapping of SUMO settings", settings)
    unknown = sorted(set(settings) - set(_KEYS))
    if unknown:
        raise ConfigError(where, f"source.{unknown[0]}", f"one of {', '.join(_KEYS)}", unknown[0])
    net = settings.get("network")
    if not isinstance(net, dict) or "nodes" not in net or "edges" not in net:
        raise ConfigError(where, "source.network", "a mapping with nodes: and edges: files", net)
    bad = sorted(set(net) - set(_NET_KEYS))
    if bad:
        raise ConfigError(
            where, f"source.network.{bad[0]}", f"one of {', '.join(_NET_KEYS)}", bad[0]
        )
    opt = lambda k: _path(where, f"source.network.{k}", net[k]) if k in net else None  # noqa: E731
    if "routes" not in settings:
        raise ConfigError(where, "source.routes", "route files (vTypes, routes, flows, the ego)")
    ego = settings.get("ego")
    if not isinstance(ego, str) or not ego:
        raise ConfigError(where, "source.ego", "the SUMO id of the ego vehicle", ego)
    kinds = settings.get("kinds", {})
    if not isinstance(kinds, dict):
        raise ConfigError(where, "source.kinds", "a mapping vType id -> kind", kinds)
    for vt, k in kinds.items():
        if k not in KIND_CODE or k == "parked":
            raise ConfigError(
                where, f"source.kinds.{vt}", f"one of {', '.join(KINDS[:4])}, motorcycle", k
            )
    return SumoSettings(
        nodes=_path(where, "source.network.nodes", net["nodes"]),
        edges=_path(where, "source.network.edges", net["edges"]),
        connections=opt("connections"),
        types=opt("types"),
        netconvert_options=_strings(where, "source.network.options", net.get("options", [])),
        routes=_paths(where, "source.routes", settings["routes"]),
        additional=_paths(where, "source.additional", settings.get("additional", [])),
        ego=ego,
        warmup=_number(where, "source.warmup", settings.get("warmup", 10.0), 0.0),
        lidar_height=_number(
            where, "source.lidar_height", settings.get("lidar_height", 1.73), 0.0
        ),
        kinds=tuple(sorted((str(k), str(v)) for k, v in kinds.items())),
        occluder_types=_strings(
            where, "source.occluder_types", settings.get("occluder_types", ["building"])
        ),
        sumo_options=_strings(where, "source.sumo_options", settings.get("sumo_options", [])),
    )


# ----------------------------------------------------------------------------- binaries, network

def sumo_home(where: str) -> Path:
    try:
        # optional: sumo (the testbed extra)
        import sumo  # the pinned eclipse-sumo wheel; never a system install
    except ImportError as e:
        raise UserError(f"{where}: SUMO is not installed (pip package eclipse-sumo): {e}") from e
    return Path(sumo.SUMO_HOME)


def sumo_version() -> str:
    # start-up: loads importlib.metadata
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("eclipse-sumo")
    except PackageNotFoundError:
        return "unknown"


def binary(where: str, name: str) -> Path:
    exe = sumo_home(where) / "bin" / name
    for cand in (exe, exe.with_suffix(".exe")):
        if cand.is_file():
            return cand
    raise UserError(f"{where}: SUMO binary '{name}' not found at {exe}")


def _sumo_env(where: str) -> dict:
    # SUMO looks up its XML schemas and type maps via SUMO_HOME
    return {**os.environ, "SUMO_HOME": str(sumo_home(where))}


def build_network(s: SumoSettings, where: str) -> Path:
    """netconvert the plain-XML inputs once; later calls reuse the cached .net.xml."""
    inputs = [
        ("nodes", s.nodes),
        ("edges", s.edges),
        ("connections", s.connections),
        ("types", s.types),
    ]
    args = [
        "--offset.disable-normalization",
        "true",
        "--no-turnarounds",
        "true",
        *s.netconvert_options,
    ]
    h = hashlib.sha256(f"netconvert {sumo_version()} {args}".encode())
    for name, p in inputs:
        if p is not None:
            h.update(name.encode() + b"\0" + p.read_bytes() + b"\0")
    out_dir = cache_root() / "sumo_net" / h.hexdigest()[:20]
    net = out_dir / "net.net.xml"
    if net.is_file():
        return net
    out_dir.mkdir(parents=True, exist_ok=True)
    flags = {"nodes": "--node-files", "edges": "--edge-files",
             "connections": "--connection-files", "types": "--type-files"}
    tmp = out_dir / f"net.{os.getpid()}.tmp.net.xml"
    cmd = [str(binary(where, "netconvert"))]
    for name, p in inputs:
        if p is not None:
            cmd += [flags[name], str(p)]
    cmd += args + ["--output-file", str(tmp)]
    r = subprocess.run(cmd, capture_output=True, text=True, env=_sumo_env(where))
    if r.returncode != 0 or not tmp.is_file():
        tmp.unlink(missing_ok=True)
        raise UserError(f"{where}: SUMO netconvert failed to build the network from "
                        f"{s.nodes.name}/{s.edges.name}: {_errors(r.stderr + r.stdout)}")
    os.replace(tmp, net)  # atomic: concurrent runs never read a half-written network
    return net


def _inputs_hash(s: SumoSettings) -> str:
    h = hashlib.sha256()
    for p in (s.nodes, s.edges, s.connections, s.types, *s.routes, *s.additional):
        if p is not None:
            h.update(p.read_bytes() + b"\0")
    return h.hexdigest()


def _errors(log: str) -> str:
    lines = [ln.strip() for ln in log.splitlines() if ln.strip().startswith("Error")]
    if not lines:
        lines = [ln.strip() for ln in log.splitlines() if ln.strip()][-3:]
    return " | ".join(lines[:4]) or "no message"


def read_occluders(
    files: tuple[Path, ...], types: tuple[str, ...], where: str
) -> list[np.ndarray]:
    """Building polygons from the additional files, as (K,2) world arrays (closing vertex
    dropped)."""
    polys = []
    for f in files:
        try:
            root = ET.parse(f).getroot()
        except ET.ParseError as e:
            raise UserError(f"{f}: not valid XML: {e}") from e
        for el in root.iter("poly"):
            if el.get("type", "") not in types:
                continue
            if el.get("geo", "false").lower() in ("1", "true"):
                raise UserError(f"{f}: poly '{el.get('id')}': geo coordinates are not supported")
            try:
                xy = np.array(
                    [[float(v) for v in p.split(",")[:2]] for p in el.get("shape", "").split()]
                )
            except ValueError as e:
                raise UserError(f"{f}: poly '{el.get('id')}': bad shape: {e}") from e
            if len(xy) > 1 and np.allclose(xy[0], xy[-1]):
                xy = xy[:-1]
            if len(xy) < 3:
                raise UserError(f"{f}: poly '{el.get('id')}': needs at least 3 vertices")
            polys.append(xy)
    return polys


# ----------------------------------------------------------------------------- the source

def _traci_api():
    """libsumo in process; traci over a socket only where libsumo cannot load (or when
    ROBMOT_SUMO_API=traci asks for it, which is how the fallback is tested)."""
    if os.environ.get("ROBMOT_SUMO_API", "libsumo") != "traci":
        try:
            import libsumo  # optional: libsumo (the testbed extra)

            return libsumo, True
        except ImportError:
            pass
    import traci  # optional: traci (the testbed extra)

    return traci, False


class SumoSource:
    name = "sumo"

    def __init__(self, s: SumoSettings, settings: dict, *, where: str, seed: int, dt: float,
                 n_frames: int):
        self.s, self.where, self.seed, self.dt, self.n_frames = s, where, seed, dt, n_frames
        # the input files' contents are part of the version: editing a committed route or
        # poly file must invalidate cached truth even though the settings did not change
        self.version = f"{SOURCE_VERSION}+sumo{sumo_version()}+{_inputs_hash(s)[:12]}"
        self.occluders = read_occluders(s.additional, s.occluder_types, where)
        self._kinds = dict(s.kinds)
        self._settings = settings

    def resolved_settings(self) -> dict:
        """The settings with every default filled in (paths as the scenario wrote them)."""
        s = self.s
        return {
            "network": {**{"options": []}, **self._settings["network"]},
            "routes": self._settings["routes"],
            "additional": self._settings.get("additional", []),
            "ego": s.ego,
            "warmup": s.warmup,
            "lidar_height": s.lidar_height,
            "kinds": dict(s.kinds),
            "occluder_types": list(s.occluder_types),
            "sumo_options": list(s.sumo_options),
        }

    # -- simulation lifetime ------------------------------------------------------
    def frames(self) -> Iterator[TruthFrame]:
        global _ACTIVE
        if _ACTIVE is not None:
            raise UserError(
                f"{self.where}: another SUMO simulation ({_ACTIVE.where}) is still open in "
                "this process; finish or close its frames() first"
            )
        net = build_network(self.s, self.where)
        api, in_process = _traci_api()
        errors = (api.TraCIException, api.FatalTraCIError)
        fd, log = tempfile.mkstemp(prefix="robmot-sumo-", suffix=".log")
        os.close(fd)
        os.environ.setdefault("SUMO_HOME", str(sumo_home(self.where)))
        _ACTIVE = self
        try:
            api.start(self._command(net, log, in_process))
            yield from self._run(api)
        except errors as e:
            _close(api)  # flushes the error log
            raise UserError(
                f"{self.where}: SUMO failed: {_errors(_read(log)) if _read(log) else e}"
            ) from e
        finally:  # every path (end, error, GeneratorExit) releases the one in-process simulation
            _close(api)
            _ACTIVE = None
            Path(log).unlink(missing_ok=True)

    def _command(self, net: Path, log: str, in_process: bool) -> list[str]:
        s = self.s
        exe = "sumo" if in_process else str(binary(self.where, "sumo"))
        cmd = [exe, "--net-file", str(net), "--route-files", ",".join(map(str, s.routes))]
        if s.additional:
            cmd += ["--additional-files", ",".join(map(str, s.additional))]
        return cmd + [
            "--step-length", repr(self.dt),
            "--seed", str(self.seed % 2**31),
            "--error-log", log,
            "--no-step-log", "true", "--duration-log.disable", "true", "--no-warnings", "true",
            # teleports and collision removal make vehicles jump or vanish: wrong truth
            "--time-to-teleport", "-1", "--collision.action", "warn",
            *s.sumo_options,
        ]

    # -- stepping -----------------------------------------------------------------
    def _run(self, api) -> Iterator[TruthFrame]:
        tc = getattr(api, "constants", api)  # traci keeps the codes in traci.constants
        self._vars = (tc.VAR_POSITION3D, tc.VAR_ANGLE, tc.VAR_SPEED, tc.VAR_STOPSTATE)
        self._static: dict[str, tuple] = {}  # SUMO id -> (int id, l, w, h, kind code)
        self.ids = {}  # SUMO id -> truth id, for tests and debugging (filled while stepping)
        self._next_id = 1
        self._warm_up(api)
        for k in range(self.n_frames):
            if k:
                api.simulation.step()
            yield self._frame(api, k)

    def _warm_up(self, api) -> None:
        """Step until warmup has passed and the ego is on the road (frame 0)."""
        limit = self.s.warmup + 600.0
        while True:
            api.simulation.step()
            self._subscribe_departed(api)
            t = api.simulation.getTime()
            if t >= self.s.warmup - 1e-9 and self.s.ego in self._static:
                return
            if t > limit or (api.simulation.getMinExpectedNumber() == 0):
                raise UserError(f"{self.where}: ego vehicle '{self.s.ego}' never entered the SUMO "
                                f"simulation (by t={t:.1f} s); check its route and depart time")

    def _subscribe_departed(self, api) -> None:
        v = api.vehicle
        for vid in api.simulation.getDepartedIDList():
            v.subscribe(vid, self._vars)
            vt = v.getTypeID(vid)
            kind = self._kinds.get(vt) or VCLASS_KIND.get(v.getVehicleClass(vid))
            if kind is None:
                raise UserError(
                    f"{self.where}: vehicle '{vid}' has vType '{vt}' of class "
                    f"'{v.getVehicleClass(vid)}', which is no road vehicle kind; map it "
                    "in source.kinds"
                )
            iid = 0 if vid == self.s.ego else self._next_id
            self._next_id += vid != self.s.ego
            self.ids[vid] = iid
            self._static[vid] = (
                iid,
                v.getLength(vid),
                v.getWidth(vid),
                v.getHeight(vid),
                KIND_CODE[kind],
            )

    def _frame(self, api, k: int) -> TruthFrame:
        if k:
            self._subscribe_departed(api)
        res = api.vehicle.getAllSubscriptionResults()
        ego = res.pop(self.s.ego, None)
        if ego is None:
            raise UserError(
                f"{self.where}: ego vehicle '{self.s.ego}' left the SUMO simulation at "
                f"frame {k}; lengthen its route or shorten the duration"
            )
        P, A, V, S = self._vars
        # rows in truth-id order: libsumo and traci return subscriptions in different orders
        res = dict(sorted(res.items(), key=lambda kv: self._static[kv[0]][0]))
        n = len(res)
        st = np.array([self._static[vid] for vid in res], dtype=np.float64).reshape(n, 5)
        front = np.array([r[P] for r in res.values()], dtype=np.float64).reshape(n, 3)
        angle = np.fromiter((r[A] for r in res.values()), np.float64, n)
        speed = np.fromiter((r[V] for r in res.values()), np.float64, n)
        stop = np.fromiter((r[S] for r in res.values()), np.int64, n)
        xyz, yaw = front_to_centre(front, angle, st[:, 1], st[:, 3])
        kind = st[:, 4].astype(np.int8)
        kind[(stop & _STOP_PARKING) != 0] = KIND_CODE["parked"]
        return TruthFrame(
            frame=k, t=k * self.dt,
            ids=st[:, 0].astype(np.int64),
            xyz=xyz, lwh=st[:, 1:4].copy(), yaw=yaw,
            velocity=speed[:, None] * np.stack([np.cos(yaw), np.sin(yaw)], axis=1),
            kind=kind,
            ego_pose=self._ego_pose(ego),
        )

    def _ego_pose(self, r: dict) -> np.ndarray:
        P, A, _, _ = self._vars
        _, length, _, _, _ = self._static[self.s.ego]
        front = np.asarray(r[P], dtype=np.float64)[None]
        c, yaw = front_to_centre(front, np.array([r[A]]), np.array([length]), np.zeros(1))
        return pose(c[0, 0], c[0, 1], c[0, 2] + self.s.lidar_height, float(yaw[0]))


def _close(api) -> None:
    try:
        api.close()  # harmless after a failed start or a previous close
    except Exception:  # traci raises when no connection is left: nothing to release
        pass


def _read(path: str) -> str:
    try:
        return Path(path).read_text(errors="replace").strip()
    except OSError:
        return ""


def front_to_centre(front: np.ndarray, angle_deg: np.ndarray, length: np.ndarray,
                    height: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """SUMO front bumper (N,3) + angle [deg, clockwise from north] -> box centre (N,3), yaw
    [rad CCW from +x]."""
    yaw = np.radians(90.0 - angle_deg)
    yaw = wrap_angle(yaw)
    xyz = front.copy()
    xyz[:, 0] -= 0.5 * length * np.cos(yaw)
    xyz[:, 1] -= 0.5 * length * np.sin(yaw)
    xyz[:, 2] += 0.5 * height
    return xyz, yaw


def pose(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    """4x4 LiDAR->world for a sensor at (x, y, z) heading yaw (x forward, y left, z up)."""
    c, s = math.cos(yaw), math.sin(yaw)
    T = np.eye(4)
    T[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    T[:3, 3] = (x, y, z)
    return T


def make_source(settings: dict, *, where: str, seed: int, dt: float, n_frames: int) -> SumoSource:
    s = parse_settings(settings, where)
    if not (isinstance(dt, (int, float)) and dt > 0):
        raise ConfigError(where, "dt", "a positive step length [s]", dt)
    return SumoSource(
        s, settings, where=where, seed=int(seed), dt=float(dt), n_frames=int(n_frames)
    )
