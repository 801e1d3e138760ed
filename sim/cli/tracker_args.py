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

from robmot.config import PRESETS, VARIANTS, preset
from sim.base.errors import ConfigError, UserError
from sim.trackers import entry
from sim.trackers.overrides import parse_sets
from sim.trackers.protocol import check_settings, factory_parameters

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

    takes = factory_parameters(e.factory)[0]
    context = {"dt": 0.1}                          # KITTI: 10 Hz
    if "preset" in takes and getattr(args, "preset", None):   # its own per-detector config
        context["preset"] = args.preset
    given = [flag for attr, flag in _ROBMOT_FLAGS if getattr(args, attr, None)
             and not (attr == "preset" and "preset" in takes)]
    if given:
        raise UserError(f"{given[0]}: a RobMOT option; tracker {name!r} takes its own settings "
                        "with --tracker-set KEY=VALUE")

    try:
        check_settings(name, e.factory, settings, "--tracker-set", prefix="--tracker-set")
    except ConfigError as exc:
        raise UserError(f"--tracker-set {exc.field.split('.', 1)[-1]}: expected "
                        f"{exc.expected}") from None
    return None, (name, settings, context)


def build_config(args):
    """preset (or preset file) -> variant -> switch flags -> --set, a validated TrackerConfig."""
    config_file = getattr(args, "config", None)
    if (args.preset is None) == (config_file is None):
        raise UserError("give one of --preset NAME or --config FILE.yaml")
    if args.preset is not None and args.preset not in PRESETS:
        raise UserError(f"unknown preset {args.preset!r}; known: {', '.join(PRESETS)}")
    changes = dict(VARIANTS.get(args.tracker, {}))
    if args.no_dt:
        changes["use_dt_noise"] = False
    if args.no_validity:
        changes["use_validity"] = False
    if args.report_coasting:
        changes["report_coasting"] = True
    for flag, name in (("association", "association"), ("validity_score", "validity_score"),
                       ("output", "output"), ("report_box", "report_box")):
        if getattr(args, flag) is not None:
            changes[name] = getattr(args, flag)
    changes.update(parse_sets(args.set))
    try:
        if config_file is not None:
            # here: start-up of every command
            from sim.trackers.preset_file import read_preset_file

            return read_preset_file(config_file).config.replace(**changes)
        return preset(args.preset, **changes)
    except (TypeError, ValueError) as exc:
        raise UserError(f"tracker configuration: {exc}") from None
