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

import math

import yaml

from sim.base.errors import ConfigError, UserError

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


def check_tracker(name: str | None, flag: str = "--tracker") -> None:
    """One line naming the flag when the tracker does not load (sim.trackers.entry says why)."""
    if name is None:
        return
    from sim.trackers import entry

    try:
        entry(name)
    except UserError as exc:
        raise UserError(f"{flag} {name}: {exc}") from None


def parse_tracker_set(items) -> dict:
    """'KEY=VALUE' strings -> {key: YAML scalar}, one line naming the bad item."""
    out = {}
    for item in items or ():
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key or not key.replace("_", "a").isalnum() or key[0].isdigit():
            raise UserError(f"--tracker-set {item!r}: expected KEY=VALUE with KEY a setting "
                            "name (letters, digits, _)")
        try:
            value = yaml.safe_load(raw) if raw.strip() else None
        except yaml.YAMLError:
            raise UserError(f"--tracker-set {key}: expected a YAML scalar, got {raw!r}") from None
        if isinstance(value, (dict, list)) or (isinstance(value, float)
                                               and not math.isfinite(value)):
            raise UserError(f"--tracker-set {key}: expected a finite scalar (number, string, "
                            f"true/false or null), got {raw!r}")
        if key in out:
            raise UserError(f"--tracker-set {key}: given twice")
        out[key] = value
    return out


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
