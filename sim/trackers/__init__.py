"""Trackers the testbed can run, by name: a small registry of factories, one protocol.

    tracker = make_tracker(name, settings={...})   # factory(**settings), sim.trackers.protocol
    tracks  = tracker.step(frame, ego_pose)         # -> robmot.Tracks, world frame
    history = tracker.finalize(history)             # list[Tracks] -> list[Tracks]

A tracker is named wherever one is taken (`--tracker`, study files' `trackers:`, a scenario's
`tracker.name`) as a registered name or as `package.module:factory`, imported and registered on
first use. Its settings are `tracker.set` in a scenario (`--tracker-set KEY=VALUE` on the
command line), passed to the factory as keyword arguments. The protocol, with a worked example:
docs/trackers.md.

The built-in trackers are RobMOT and its variants (robmot.config.VARIANTS), `nearest` (the naive
floor), the `oracle`s (the ceiling) and the peer `castrack` (sim.trackers.castrack, CasTrack's
own settings and per-detector configs, under the protocol). RobMOT's kind's settings are
RobMOT's: the scenario's preset
(`tracker.preset`, or a preset file `tracker.config`) with `tracker.set` as TrackerConfig
fields on top, resolved into one robmot.TrackerConfig that the factory receives as `config`.
"""
from __future__ import annotations

import importlib
import importlib.util
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from robmot.config import VARIANTS, TrackerConfig, preset
from robmot.tracker import Tracker, finalize_output
from robmot.types import Tracks
from sim.base.errors import UserError
from sim.trackers.protocol import (
    CONTEXT,
    Checked,
    TestbedTracker,
    TrackerFactory,
    _at,
    _first_line,
    call_factory,
    check_settings,
    check_tracks,
    make_tracks,
)

__all__ = ["TRACKERS", "Checked", "TestbedTracker", "TrackerEntry", "TrackerFactory",
           "check_settings", "check_tracks", "entry", "is_known", "make_tracker", "make_tracks",
           "register_tracker", "uses_robmot_config"]


@dataclass(frozen=True)
class TrackerEntry:
    """A registered tracker. robmot_config: the factory takes one robmot.TrackerConfig,
    `config` (the built-ins); else its settings as keyword arguments (the protocol)."""

    name: str
    factory: Callable[..., Any] | str      # "module:attr" until first use
    robmot_config: bool = False

    def resolved(self) -> Callable[..., Any]:
        if isinstance(self.factory, str):
            return _import_factory(self.name, self.factory)
        return self.factory


class RobmotAdapter:
    """RobMOT on simulated detections: sees only boxes and scores, never truth ids."""

    def __init__(self, name: str, config: TrackerConfig):
        self.name = name
        self.config = config
        self._tracker = Tracker(config)

    def step(self, frame, ego_pose=None) -> Tracks:
        return self._tracker.step(frame.detections, ego_pose)

    def finalize(self, history: list[Tracks]) -> list[Tracks]:
        return finalize_output(history, self.config)


# What `robmot track` writes for a variant, beside its TrackerConfig overrides (VARIANTS): its
# factory's `writing` ({sim.kitti.track.Writing field: value}), as any tracker declares it.
# robmot-code is the authors' code choices in the tracker and what their C++ writes: it tracks
# the bottom face's centre and writes the C++'s output rule and projected 2D boxes.
VARIANT_WRITING: dict[str, dict[str, str]] = {
    "robmot-code": {"box2d": "projected", "output_rule": "code", "point": "bottom"},
}


def _robmot_factory(variant: str) -> Callable[[TrackerConfig], RobmotAdapter]:
    overrides = VARIANTS[variant]

    def factory(config: TrackerConfig) -> RobmotAdapter:
        return RobmotAdapter(variant, config.replace(**overrides) if overrides else config)

    if variant in VARIANT_WRITING:
        factory.writing = dict(VARIANT_WRITING[variant])  # type: ignore[attr-defined]
    return factory


_REGISTRY: dict[str, TrackerEntry] = {}


TRACKERS: dict[str, Any] = {}      # name -> factory: the registry's names, as older code reads it


def register_tracker(name: str, factory: Callable[..., Any] | str, *,
                     robmot_config: bool = False) -> None:
    """Register your own tracker: factory(**settings) -> object with step (finalize optional).
    `robmot_config=True` for a factory of RobMOT's kind, taking one TrackerConfig `config`."""
    _REGISTRY[name] = TrackerEntry(name, factory, robmot_config)
    TRACKERS[name] = factory


def _unregister(name: str) -> None:
    _REGISTRY.pop(name, None)
    TRACKERS.pop(name, None)


for _v in VARIANTS:
    register_tracker(_v, _robmot_factory(_v), robmot_config=True)
register_tracker("oracle", "sim.trackers.oracle:make_tracker", robmot_config=True)
register_tracker("oracle-cv", "sim.trackers.oracle:make_cv_tracker", robmot_config=True)
register_tracker("nearest", "sim.trackers.nearest:make_preset_tracker", robmot_config=True)
register_tracker("ab3dmot", "sim.trackers.ab3dmot:make_tracker")
register_tracker("castrack", "sim.trackers.castrack:make_tracker")


def known_text() -> str:
    return (f"known: {', '.join(sorted(_REGISTRY))}, or your own as 'package.module:factory' "
            "(importable from the Python path)")


def entry(name) -> TrackerEntry:
    """The registry entry of `name`, importing a 'package.module:factory' on first use;
    a UserError that says what failed: unknown name, module not found, the module's own import
    failing, no such factory, not callable."""
    if not isinstance(name, str) or not name:
        raise UserError(f"tracker {name!r}: expected a tracker name; {known_text()}")
    e = _REGISTRY.get(name)
    if e is None and name in TRACKERS:          # put into TRACKERS directly (older code)
        register_tracker(name, TRACKERS[name])
        e = _REGISTRY[name]
    if e is None:
        mod, sep, attr = name.partition(":")
        if not (sep and mod and attr):
            raise UserError(f"unknown tracker {name!r}; {known_text()}")
        factory = _import_factory(name, name)
        register_tracker(name, factory)
        e = _REGISTRY[name]
    if isinstance(e.factory, str):
        e = TrackerEntry(e.name, e.resolved(), e.robmot_config)
        _REGISTRY[name] = e
    TRACKERS[name] = e.factory          # the names' view stays in step with the registry
    return e


def _import_factory(name: str, spec: str) -> Callable[..., Any]:
    mod, _, attr = spec.partition(":")
    try:
        found = importlib.util.find_spec(mod)
    except (ImportError, ValueError) as exc:     # a parent package missing or broken
        found, parent_exc = None, exc
    else:
        parent_exc = None
    if found is None:
        where = ", ".join(repr(p) for p in sys.path[:3] if p) or "''"
        why = f" ({type(parent_exc).__name__}: {parent_exc})" if parent_exc is not None and \
            not isinstance(parent_exc, ModuleNotFoundError) else ""
        raise UserError(f"tracker {name!r}: module {mod!r} not found on the Python path{why} "
                        f"(searched sys.path, which starts {where}: install the package, run "
                        "from its folder, or add it to PYTHONPATH)")
    try:
        module = importlib.import_module(mod)
    except Exception as exc:     # the plugin's own import failed: say why, and where
        raise UserError(f"tracker {name!r}: importing module {mod!r} failed: "
                        f"{type(exc).__name__}: {_first_line(exc)}{_at(exc)}") from exc
    obj = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            have = sorted(k for k, v in vars(module).items()
                          if callable(v) and not k.startswith("_")
                          and getattr(v, "__module__", None) == module.__name__)
            raise UserError(f"tracker {name!r}: module {mod!r} has no {attr!r} (its callables: "
                            f"{', '.join(have) or 'none'})")
        obj = getattr(obj, part)
    if not callable(obj):
        raise UserError(f"tracker {name!r}: {mod}.{attr} is a {type(obj).__name__}, expected a "
                        "callable factory returning a tracker")
    return obj


def is_known(name) -> bool:
    """A registered name, or a `module:factory` spec that imports (then registered)."""
    try:
        entry(name)
    except UserError:
        return False
    return True


def uses_robmot_config(name: str) -> bool:
    """Its settings are RobMOT's (preset + TrackerConfig fields): the built-in trackers."""
    return entry(name).robmot_config


def make_tracker(name: str, config: TrackerConfig | None = None, *,
                 settings: dict | None = None, context: dict | None = None) -> TestbedTracker:
    """The tracker `name`: a built-in gets `config` (a TrackerConfig); any other gets
    `settings` as keyword arguments (plus the CONTEXT arguments it takes, from `context`) and
    is checked frame by frame (sim.trackers.protocol.Checked)."""
    e = entry(name)
    if e.robmot_config:
        if config is None:
            config = preset("casa")
        return e.factory(config)
    if config is not None and settings is None:
        raise TypeError(f"make_tracker({name!r}, config): tracker {name!r} takes its settings "
                        "as keyword arguments: make_tracker(name, settings={...})")
    ctx = {k: v for k, v in (context or {}).items() if k in CONTEXT}
    settings = dict(settings or {})
    return Checked(name, call_factory(name, e.factory, settings, ctx), settings)
