"""The testbed's tracker protocol: what any tracker (RobMOT, the built-ins, yours) must be.

    tracker = factory(**settings)                  # settings: tracker.set / --tracker-set
    tracks  = tracker.step(frame, ego_pose)         # -> robmot.Tracks (world frame), per frame
    history = tracker.finalize(history)             # optional: list[Tracks] -> list[Tracks]
    tracker.provides                                # optional: the optional Tracks fields it fills
    factory.search_space                            # optional: what `robmot tune` may search

`frame` carries `detections` (a robmot.Detections in the LiDAR frame: xyz, lwh, yaw, score),
`frame` (the frame number) and `bbox2d` ((M, 4) image boxes x1 y1 x2 y2 of the detections, when
the source has a camera: `robmot track` on KITTI files, a KITTI replay; else None). On
simulated runs it is a sim.base.frames.SensorFrame, whose `truth_id` and `origin` are there for
oracles only. `ego_pose` is the 4x4 LiDAR->world transform (None: identity).

The factory gets its settings as keyword arguments and nothing else (the testbed adds two
context arguments when the factory has a parameter of that name and the settings do not set
it: `dt`, the frame interval in seconds, and `preset`, the name of the detector the
detections come from or imitate — the scenario's tracker.preset, `--preset` — for trackers
with a configuration per detector). Settings a factory does not take are refused before any
run, naming the setting and the ones it takes.

Fields: `ids`, `xyz`, `lwh`, `yaw` are required; `make_tracks` fills the optional ones a tracker
leaves out and records which it gave, so that a metric needing a field the tracker did not give
is reported as not available (null, with the reason), never computed from a stand-in:

    reported   what the tracker outputs this frame (default: every row)
    confirmed  the track is confirmed (default: = reported)
    matched    updated with a detection this frame (default: det_index >= 0 when det_index is
               given)
    det_index  index of the detection used this frame, -1 when coasting (ghost, re-id,
               latency and never-confirmed metrics follow it)
    xyz_pred   the prior x_{t|t-1} of this frame (the drift metric uses it)
    velocity, P_diag, certainty, score   shown in recordings

A tracker that builds robmot.Tracks itself fills every field; one that cannot give some of them
says so with `provides = ("det_index", ...)` (the optional fields it does fill).
"""
from __future__ import annotations

import inspect
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from robmot.types import Tracks
from sim.base.errors import ConfigError, UserError

REQUIRED = ("ids", "xyz", "lwh", "yaw")
OPTIONAL = ("reported", "confirmed", "matched", "det_index", "xyz_pred", "velocity", "P_diag",
            "certainty", "score")
FIELDS = REQUIRED + OPTIONAL
# (trailing shape, kind) of each Tracks field: f float, i integer, b bool
_SHAPES: dict[str, tuple[tuple[int, ...], str]] = {
    "ids": ((), "i"), "xyz": ((3,), "f"), "xyz_pred": ((3,), "f"), "lwh": ((3,), "f"),
    "yaw": ((), "f"), "velocity": ((2,), "f"), "P_diag": ((6,), "f"), "confirmed": ((), "b"),
    "certainty": ((), "f"), "matched": ((), "b"), "det_index": ((), "i"), "score": ((), "f"),
    "reported": ((), "b")}
CONTEXT = ("dt", "preset")   # what the testbed passes when a factory takes it and no setting does


class TestbedTracker(Protocol):
    def step(self, frame: Any, ego_pose: np.ndarray | None) -> Tracks: ...


TrackerFactory = Callable[..., TestbedTracker]


# --------------------------------------------------------------------------------------------
# building Tracks
# --------------------------------------------------------------------------------------------
def make_tracks(ids, xyz, lwh, yaw, *, frame: int = 0, reported=None, confirmed=None,
                matched=None, det_index=None, xyz_pred=None, velocity=None, P_diag=None,
                certainty=None, score=None, bbox2d=None) -> Tracks:
    """A robmot.Tracks from the fields a tracker has; the others filled with stand-ins that
    no metric reads (the fields given are recorded, see the module docstring). `bbox2d`
    ((T, 4) x1 y1 x2 y2, nan where none): image boxes the tracker carries, which `robmot track`
    writes for its reported rows instead of the matched detection's."""
    ids = np.asarray(ids, np.int64).reshape(-1)
    n = ids.size
    given = {k for k, v in (("reported", reported), ("confirmed", confirmed),
                            ("matched", matched), ("det_index", det_index),
                            ("xyz_pred", xyz_pred), ("velocity", velocity),
                            ("P_diag", P_diag), ("certainty", certainty),
                            ("score", score)) if v is not None}
    xyz = np.asarray(xyz, np.float64).reshape(n, 3) if n else np.zeros((0, 3))
    rep = np.ones(n, bool) if reported is None else np.asarray(reported, bool)
    di = np.full(n, -1, np.int64) if det_index is None else np.asarray(det_index, np.int64)
    if matched is None and det_index is not None:     # matched: updated with a detection
        matched = di >= 0
        given.add("matched")
    t = Tracks(
        ids=ids, xyz=xyz,
        xyz_pred=xyz.copy() if xyz_pred is None else np.asarray(xyz_pred, np.float64),
        lwh=np.asarray(lwh, np.float64).reshape(n, 3) if n else np.zeros((0, 3)),
        yaw=np.asarray(yaw, np.float64).reshape(n), velocity=(
            np.zeros((n, 2)) if velocity is None else np.asarray(velocity, np.float64)),
        P_diag=np.zeros((n, 6)) if P_diag is None else np.asarray(P_diag, np.float64),
        confirmed=rep.copy() if confirmed is None else np.asarray(confirmed, bool),
        certainty=np.zeros(n) if certainty is None else np.asarray(certainty, np.float64),
        matched=np.ones(n, bool) if matched is None else np.asarray(matched, bool),
        det_index=di,
        score=np.full(n, np.nan) if score is None else np.asarray(score, np.float64),
        reported=rep, frame=int(frame))
    object.__setattr__(t, "_given", frozenset(given))
    if bbox2d is not None:
        b = np.asarray(bbox2d, np.float64)
        if b.shape != (n, 4):
            raise ValueError(f"make_tracks: bbox2d of shape {b.shape}, expected ({n}, 4)")
        object.__setattr__(t, "_bbox2d", b)
    return t


def given_fields(tracks: Tracks) -> frozenset[str] | None:
    """The optional fields make_tracks was given, None for a Tracks built whole."""
    return tracks.__dict__.get("_given")


def check_tracks(tracks, name: str, frame: int, n_detections: int | None = None) -> None:
    """UserError naming the field, its shape and the expected one unless `tracks` is a valid
    robmot.Tracks (one row per track, unique ids, finite positions)."""
    where = f"tracker {name!r}, frame {frame}: step() returned"
    if not isinstance(tracks, Tracks):
        raise UserError(f"{where} {type(tracks).__name__}, expected a robmot.Tracks "
                        "(sim.trackers.make_tracks builds one from the fields you have)")
    try:
        ids = np.asarray(tracks.ids)
    except AttributeError:
        raise UserError(f"{where} a Tracks without ids") from None
    if ids.ndim != 1:
        raise UserError(f"{where} Tracks.ids of shape {ids.shape}, expected (T,)")
    n = ids.shape[0]
    for k, (tail, kind) in _SHAPES.items():
        try:
            a = np.asarray(getattr(tracks, k))
        except AttributeError:
            raise UserError(f"{where} a Tracks without {k}") from None
        want = (n, *tail)
        if a.shape != want:
            raise UserError(f"{where} Tracks.{k} of shape {a.shape}, expected "
                            f"{_shape_text(tail)} with T = len(ids) = {n}")
        ok = {"f": a.dtype.kind in "fiu", "i": a.dtype.kind in "iu",
              "b": a.dtype.kind == "b"}[kind] if n else True
        if not ok:
            what = {"f": "numbers", "i": "integers", "b": "booleans"}[kind]
            raise UserError(f"{where} Tracks.{k} of dtype {a.dtype}, expected {what}")
    if n and np.unique(ids).size != n:
        dup = int(ids[np.flatnonzero(np.bincount(np.unique(ids, return_inverse=True)[1]) > 1)[0]])
        raise UserError(f"{where} track id {dup} more than once in Tracks.ids (one row a track)")
    for k in ("xyz", "lwh", "yaw"):
        a = np.asarray(getattr(tracks, k), np.float64)
        if n and not np.isfinite(a).all():
            raise UserError(f"{where} a non-finite value in Tracks.{k}")
    if n_detections is not None and n:
        di = np.asarray(tracks.det_index)
        bad = di >= n_detections
        if bad.any():
            raise UserError(f"{where} Tracks.det_index {int(di[bad][0])}, but the frame has "
                            f"{n_detections} detections (expected -1 or 0..{n_detections - 1})")


def _shape_text(tail: tuple[int, ...]) -> str:
    return "(T,)" if not tail else f"(T, {', '.join(map(str, tail))})"


class Checked:
    """A plugin tracker, checked: every step's Tracks validated (one line naming the field),
    `finalize` optional, and the Tracks fields it provided collected for the metrics."""

    def __init__(self, name: str, tracker, settings: dict | None = None):
        self.name = name
        self.tracker = tracker
        self.settings = dict(settings or {})     # what its factory was called with
        declared = getattr(tracker, "provides", None)
        if declared is not None:
            unknown = sorted(set(declared) - set(FIELDS))
            if isinstance(declared, str) or unknown:
                bad = declared if isinstance(declared, str) else unknown[0]
                raise UserError(f"tracker {name!r}: provides names {bad!r}, which is no "
                                f"optional Tracks field (one of: {', '.join(OPTIONAL)})")
            declared = frozenset(declared) & frozenset(OPTIONAL)
        self._declared = declared
        self._given: frozenset[str] | None = None
        self._frame = 0

    @property
    def provides(self) -> frozenset[str]:
        """The optional fields the tracker fills: those it declares, else those make_tracks
        was given on every frame so far (and `reported`: left out, every row is output), else
        (Tracks built whole) all."""
        if self._declared is not None:
            return self._declared
        return frozenset(OPTIONAL) if self._given is None else self._given | {"reported"}

    def step(self, frame, ego_pose=None) -> Tracks:
        try:
            out = self.tracker.step(frame, ego_pose)
        except UserError:
            raise
        except Exception as exc:
            raise UserError(f"tracker {self.name!r}, frame {self._frame}: step() raised "
                            f"{type(exc).__name__}: {_first_line(exc)}{_at(exc)}") from exc
        n_det = len(frame.detections) if hasattr(frame, "detections") else None
        check_tracks(out, self.name, self._frame, n_det)
        given = given_fields(out)
        if given is not None:   # a field counts as provided when given on every frame
            self._given = given if self._given is None else self._given & given
        self._frame += 1
        return out

    def finalize(self, history: list[Tracks]) -> list[Tracks]:
        fin = getattr(self.tracker, "finalize", None)
        if fin is None:
            return history
        try:
            out = fin(history)
        except Exception as exc:
            raise UserError(f"tracker {self.name!r}: finalize() raised {type(exc).__name__}: "
                            f"{_first_line(exc)}{_at(exc)}") from exc
        if not isinstance(out, list) or len(out) != len(history):
            raise UserError(
                f"tracker {self.name!r}: finalize() returned "
                f"{type(out).__name__}{'' if not hasattr(out, '__len__') else f' of {len(out)}'}"
                f", expected a list of {len(history)} Tracks (one a frame)"
            )
        for t, tr in enumerate(out):
            check_tracks(tr, self.name, t)
        return out


# --------------------------------------------------------------------------------------------
# settings
# --------------------------------------------------------------------------------------------
def factory_parameters(factory) -> tuple[dict[str, Any], bool]:
    """({name: default or inspect.Parameter.empty}, takes **kwargs) of a factory's keywords."""
    try:
        sig = inspect.signature(factory)
    except (TypeError, ValueError):
        return {}, True
    params, var_kw = {}, False
    for p in sig.parameters.values():
        if p.kind is p.VAR_KEYWORD:
            var_kw = True
        elif p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY):
            params[p.name] = p.default
    return params, var_kw


def check_settings(name: str, factory, settings: dict, where: str,
                   prefix: str = "tracker.set") -> None:
    """ConfigError naming `prefix`.KEY for a setting the factory does not take."""
    params, var_kw = factory_parameters(factory)
    if var_kw:
        return
    for k in settings:
        if k not in params:
            known = ", ".join(f"{p}={_default_text(d)}" for p, d in params.items()) or "none"
            raise ConfigError(where, f"{prefix}.{k}",
                              f"a setting of tracker {name!r} (its factory takes: {known})")


def _default_text(d) -> str:
    return "required" if d is inspect.Parameter.empty else repr(d)


def call_factory(name: str, factory, settings: dict, context: dict) -> Any:
    """factory(**settings, plus the context arguments it takes and the settings leave out);
    one line naming the tracker and the call when it raises."""
    params, var_kw = factory_parameters(factory)
    kwargs = dict(settings)
    for k, v in context.items():
        if k in params and k not in kwargs:
            kwargs[k] = v
    try:
        tracker = factory(**kwargs)
    except UserError:
        raise
    except Exception as exc:
        call = ", ".join(f"{k}={v!r}" for k, v in kwargs.items())
        hint = ""
        if isinstance(exc, TypeError) and "positional argument" in str(exc):
            hint = (" (a factory receives its settings as keyword arguments, from tracker.set "
                    "or --tracker-set KEY=VALUE; the testbed passes no TrackerConfig)")
        raise UserError(f"tracker {name!r}: {_callable_name(factory)}({call}) raised "
                        f"{type(exc).__name__}: {_first_line(exc)}{hint}{_at(exc)}") from exc
    if not callable(getattr(tracker, "step", None)):
        raise UserError(f"tracker {name!r}: {_callable_name(factory)}() returned "
                        f"{type(tracker).__name__}, expected an object with "
                        "step(frame, ego_pose) -> robmot.Tracks")
    return tracker


def _callable_name(f) -> str:
    return getattr(f, "__qualname__", None) or getattr(f, "__name__", None) or repr(f)


def _first_line(exc: BaseException) -> str:
    s = str(exc).strip()
    return s.splitlines()[0] if s else "(no message)"


def _at(exc: BaseException) -> str:
    """' (file.py:LINE)' of the innermost frame outside the testbed, where the error arose."""
    import traceback  # start-up: loads traceback

    frames = traceback.extract_tb(exc.__traceback__)
    for fr in reversed(frames):
        if "/sim/trackers/protocol.py" not in fr.filename.replace("\\", "/"):
            return f" ({Path(fr.filename).name}:{fr.lineno})"
    return ""
