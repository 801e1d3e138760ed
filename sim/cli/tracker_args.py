"""`--tracker` and `--tracker-set`, the same on every command that runs a tracker.

    --tracker NAME|package.module:factory    a built-in (robmot, its variants, nearest, oracle)
                                             or your own factory, imported from the Python path
    --tracker-set KEY=VALUE                  one of the tracker's settings (repeatable): for your
                                             own tracker a keyword argument of its factory, for
                                             RobMOT's kind a TrackerConfig field; VALUE is read
                                             as a YAML scalar (2, 0.5, true, greedy, null)

The protocol a tracker follows: sim.trackers.protocol, docs/trackers.md.
"""
from __future__ import annotations

from sim.base.errors import ConfigError, UserError
from sim.trackers import entry
from sim.trackers.choice import (  # noqa: F401  (check_tracker, parse_tracker_set: re-exported)
    check_tracker,
    other_tracker,
    parse_tracker_set,
    robmot_config,
)

TRACKER_HELP = ("tracker: a built-in name (robmot, robmot-no-dt, robmot-no-validity, "
                "robmot-code, robmot-std; the peers castrack and ab3dmot; nearest, oracle, "
                "oracle-cv) or your own as package.module:factory (docs/trackers.md)")
SET_HELP = ("a setting of the tracker, repeatable: a keyword argument of your factory, or a "
            "TrackerConfig field for RobMOT's kind; VALUE is a YAML scalar, e.g. max_age=30")


def add_tracker_arguments(p, default: str | None = None, default_text: str | None = None, *,
                          tracker_help: str | None = None, set_help: str | None = None,
                          repeatable: bool = False) -> None:
    """--tracker (once, or repeatable) and --tracker-set on parser or group `p`; a command
    says what they mean for it with tracker_help / set_help."""
    p.add_argument("--tracker", default=None if repeatable else default, metavar="NAME",
                   action="append" if repeatable else "store",
                   help=tracker_help or f"{TRACKER_HELP} (default: {default_text or default})")
    p.add_argument("--tracker-set", action="append", default=[], metavar="KEY=VALUE",
                   dest="tracker_set", help=set_help or SET_HELP)


def tracker_overrides(args) -> list[str]:
    """The scenario overrides of --tracker and --tracker-set (checked first, naming the flag)."""
    check_tracker(getattr(args, "tracker", None))
    out = [f"tracker.name={args.tracker}"] if getattr(args, "tracker", None) else []
    items = getattr(args, "tracker_set", None) or []
    parse_tracker_set(items)                 # checked: one line naming the bad item
    return out + [f"tracker.set.{item.partition('=')[0].strip()}="
                  f"{item.partition('=')[2].strip()}" for item in items]


def renamed(exc: ConfigError, args) -> UserError:
    """A scenario's error on a setting given with --tracker-set, said of the flag."""
    keys = parse_tracker_set(getattr(args, "tracker_set", None))
    if exc.field.startswith("tracker.set.") and exc.field[len("tracker.set."):] in keys:
        return UserError(f"--tracker-set {exc.field[len('tracker.set.'):]}: expected "
                         f"{exc.expected}")
    return exc


# `robmot track`'s choice of tracker (and `robmot bench`'s): RobMOT's configuration from
# --preset/--config, the variant, the switch flags and --set, or another tracker's settings
_ROBMOT_FLAGS = (("no_dt", "--no-dt"), ("no_validity", "--no-validity"),
                 ("association", "--association"), ("validity_score", "--validity-score"),
                 ("output", "--output"), ("report_box", "--report-box"),
                 ("report_coasting", "--report-coasting"), ("set", "--set"),
                 ("preset", "--preset"), ("config", "--config"))


def build_tracker(args):
    """(config, plugin): RobMOT's TrackerConfig for its kind (plugin None), or (None,
    (name, settings)) for any other tracker (checked: it loads, its settings are its own)."""
    name = getattr(args, "tracker", None) or "robmot"
    check_tracker(name)
    e = entry(name)
    if name in ("oracle", "oracle-cv"):
        raise UserError(f"--tracker {name}: the oracle needs the truth behind every detection, "
                        "which KITTI detection files do not carry (use it in `robmot run`)")
    settings = parse_tracker_set(getattr(args, "tracker_set", None))
    if e.robmot_config:
        if settings:       # RobMOT's kind: --tracker-set is --set
            args.set = list(args.set) + [f"{k}={'' if v is None else v}"
                                         for k, v in settings.items()]
        return build_config(args), None

    given = [(attr, flag) for attr, flag in _ROBMOT_FLAGS if getattr(args, attr, None)]
    return None, other_tracker(name, settings, getattr(args, "preset", None), given)


def build_config(args):
    """preset (or preset file) -> variant -> switch flags -> --set, a validated TrackerConfig
    (sim.trackers.choice.robmot_config of the options)."""
    return robmot_config(args.preset, getattr(args, "config", None), args.tracker,
                         no_dt=args.no_dt, no_validity=args.no_validity,
                         report_coasting=args.report_coasting, association=args.association,
                         validity_score=args.validity_score, output=args.output,
                         report_box=args.report_box, sets=args.set)
