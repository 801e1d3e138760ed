"""Tracker overrides: TrackerConfig fields set on top of a preset, the one parser every place
that takes them uses.

Two forms reach it:
  - a mapping of YAML values (a scenario's `tracker.set`, a preset file's `set:`):
    `tracker_config(preset, changes, where, prefix=...)` checks each field against its
    TrackerConfig type and returns the configuration; a wrong one is a ConfigError naming
    `prefix`.field;
  - `FIELD=VALUE` text (`robmot track --set`, `robmot tune --set`): `parse_sets(items)` types
    each value by its field (true/yes/on/1 for a switch, int, float, else the text), a wrong
    one is a UserError naming `--set FIELD`.
Both look fields up in the one table of TrackerConfig's fields and their types
(`field_defaults`).
"""
from __future__ import annotations

import math
import re
from dataclasses import fields

from robmot.config import TrackerConfig, preset
from sim.base.errors import ConfigError, UserError
from sim.base.fields import MAX_NUMBER, _is_num


def field_defaults() -> dict:
    """TrackerConfig's fields, in their order, with their defaults (whose types are theirs)."""
    return {f.name: f.default for f in fields(TrackerConfig)}


# ----------------------------------------------------------------------------------------
# a mapping of YAML values

# a number YAML 1.1 (PyYAML) reads as a string: an exponent without a dot or sign (1e-3, 5E3)
_YAML11_FLOAT = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


def tracker_config(preset_name: str, changes: dict, where: str, *, prefix: str = "tracker.set",
                   base=None):
    """(base or robmot.preset(preset)).replace(**changes); robmot's errors become
    ConfigErrors naming `prefix`.field."""
    types = field_defaults()
    base = preset(preset_name) if base is None else base
    changes = dict(changes)
    for k, v in changes.items():
        if k not in types:
            raise ConfigError(where, f"{prefix}.{k}",
                              f"a TrackerConfig field (one of: {', '.join(sorted(types))})")
        want = type(getattr(base, k))
        if want is float and isinstance(v, str) and _YAML11_FLOAT.fullmatch(v.strip()):
            v = changes[k] = float(v)     # YAML 1.1 reads 1e-3 (no dot) as a string
        if want is bool:
            ok, expected = isinstance(v, bool), "true or false"
        elif want is str:
            ok, expected = isinstance(v, str), "a string"
        else:
            number = isinstance(v, (int, float)) and not isinstance(v, bool) and (
                want is float or isinstance(v, int))
            expected = "a number" if want is float else "an integer"
            if number and not _is_num(v) and math.isfinite(v):
                expected += f" within ±{MAX_NUMBER:g}"      # the reason, not the type
            ok = number and _is_num(v)
        if not ok:
            raise ConfigError(where, f"{prefix}.{k}", expected, v)
    try:
        return base.replace(**{k: (float(v) if type(getattr(base, k)) is float else v)
                               for k, v in changes.items()})
    except ValueError as exc:
        msg = str(exc)
        bad = next((k for k in changes if f".{k}" in msg or f"{k}" in msg.split(":")[0]),
                   next(iter(changes), "?"))
        expected = msg.split(": ", 1)[-1]
        expected = expected[len("expected "):] if expected.startswith("expected ") else expected
        raise ConfigError(where, f"{prefix}.{bad}", expected) from None


# ----------------------------------------------------------------------------------------
# FIELD=VALUE text

def parse_sets(items) -> dict:
    """'field=value' strings -> typed overrides, typed by the TrackerConfig field's default."""
    defaults = field_defaults()
    out = {}
    for item in items:
        name, sep, raw = item.partition("=")
        name, raw = name.strip(), raw.strip()
        if not sep or not name:
            raise UserError(f"--set {item!r}: expected FIELD=VALUE")
        if name not in defaults:
            raise UserError(f"--set {name}: unknown TrackerConfig field; known: "
                            f"{', '.join(defaults)}")
        out[name] = _typed(name, raw, defaults[name])
    return out


def _typed(name, raw, default):
    if isinstance(default, bool):
        low = raw.lower()
        if low in ("true", "yes", "on", "1"):
            return True
        if low in ("false", "no", "off", "0"):
            return False
        raise UserError(f"--set {name}: expected true or false, got {raw!r}")
    if isinstance(default, (int, float)):
        kind = type(default)
        try:
            return kind(raw) if kind is float else int(raw)
        except ValueError:
            what = "a number" if kind is float else "an integer"
            raise UserError(f"--set {name}: expected {what}, got {raw!r}") from None
    return raw
