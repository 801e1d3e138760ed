"""Reading config files field by field: every error names the file and the dotted field.

Two readers, one for each way a config section is declared:

  Fields              a mapping read key by key by its section's code (scenario, sources,
                      study, regression suite, preset and profile files): `Fields(d, where,
                      "source.ego", known).number("speed", lo=0)`
  config_from_dict    a mapping read into a frozen dataclass whose type hints say what each
                      field takes (the sensor and noise sections, sim.sensor.config); the
                      dataclass's __post_init__ checks ranges with `need`, raising OutOfRange

Both raise one sim.base.errors.ConfigError naming the file (`where`), the dotted field and what
was expected; their wording differs where their sections always worded it differently
(e.g. an unknown key: "a known field name (one of: ...)" here, "one of the known fields
[...]" for a dataclass section), and tests and users rely on both.
"""
from __future__ import annotations

import math
import typing
from collections.abc import Iterable
from dataclasses import fields
from typing import Any

import numpy as np

from sim.base.errors import ConfigError

REQUIRED = object()
# sizes bounded up front, so an absurd value is one error line, not a MemoryError minutes on
MAX_NUMBER = 1e6          # |value| of any non-integer scenario number
MAX_SEED = 2**63 - 1      # a run's seed: a study's results.parquet keeps seeds as int64


# --------------------------------------------------------------------------------------------
# Fields: a mapping read key by key
# --------------------------------------------------------------------------------------------
def _type_name(v: object) -> str:
    return {dict: "a mapping", list: "a list", str: "a string", bool: "a boolean",
            type(None): "nothing (null)"}.get(type(v), type(v).__name__)


class Fields:
    """Reads one mapping of a config file; every error names the file and the dotted field.

    Unknown keys are rejected on construction, so a typo never silently becomes a default."""

    def __init__(self, d: object, where: str, path: str, known: Iterable[str]) -> None:
        self.where, self.path, self.known = where, path, tuple(known)
        if d is None:
            d = {}
        if not isinstance(d, dict):
            raise ConfigError(where, path or "<top level>", "a mapping", _type_name(d))
        for k in d:
            if k not in self.known:
                raise ConfigError(where, self.name(str(k)),
                                  f"a known field name (one of: {', '.join(sorted(self.known))})")
        self.d = d

    def name(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def has(self, key: str) -> bool:
        return key in self.d and self.d[key] is not None

    def error(self, key: str, expected: str, got: Any = None) -> ConfigError:
        return ConfigError(self.where, self.name(key), expected, got)

    def raw(self, key: str, default: Any = REQUIRED) -> Any:
        if key not in self.d or self.d[key] is None:
            if default is REQUIRED:
                raise ConfigError(
                    self.where, self.name(key), "a value (required field is missing)"
                )
            return default
        return self.d[key]

    def number(self, key: str, default: Any = REQUIRED, *, lo: float | None = None,
               hi: float | None = None, gt: float | None = None, integer: bool = False) -> Any:
        v = self.raw(key, default)
        if v is None:
            return None
        what = "an integer" if integer else "a number"
        if (
            isinstance(v, bool)
            or not isinstance(v, (int, float))
            or (integer and not isinstance(v, int))
        ):
            raise self.error(key, what, v)
        if not math.isfinite(v):
            raise self.error(key, f"a finite {what[2:] if integer else 'number'}", v)
        if not integer and abs(v) > MAX_NUMBER:
            raise self.error(key, f"a number within ±{MAX_NUMBER:g}", v)
        if gt is not None and not v > gt:
            raise self.error(key, f"{what} > {gt}", v)
        if lo is not None and v < lo:
            raise self.error(key, f"{what} >= {lo}", v)
        if hi is not None and v > hi:
            raise self.error(key, f"{what} <= {hi}", v)
        return int(v) if integer else float(v)

    def string(self, key: str, default: Any = REQUIRED,
               choices: Iterable[str] | None = None) -> str | None:
        v = self.raw(key, default)
        if v is None:
            return None
        if not isinstance(v, str):
            raise self.error(key, "a string" if choices is None else f"one of {list(choices)}", v)
        if choices is not None and v not in choices:
            raise self.error(key, f"one of {list(choices)}", v)
        return v

    def boolean(self, key: str, default: Any = REQUIRED) -> bool:
        v = self.raw(key, default)
        if not isinstance(v, bool):
            raise self.error(key, "true or false", v)
        return v

    def mapping(self, key: str, default: Any = REQUIRED) -> dict[Any, Any]:
        v = self.raw(key, default)
        if not isinstance(v, dict):
            raise self.error(key, "a mapping", _type_name(v))
        return v

    def items(self, key: str, default: Any = REQUIRED) -> list[Any]:
        v = self.raw(key, default)
        if not isinstance(v, list):
            raise self.error(key, "a list", _type_name(v))
        return v

    def sub(self, key: str, known: Iterable[str], default: Any = REQUIRED) -> Fields:
        return Fields(self.raw(key, default), self.where, self.name(key), known)

    def vector(self, key: str, n: int, default: Any = REQUIRED, *,
               positive: bool = False) -> np.ndarray | None:
        v = self.raw(key, default)
        if v is None:
            return None
        expected = f"a list of {n} {'positive ' if positive else ''}numbers"
        if not isinstance(v, (list, tuple)) or len(v) != n or not all(_is_num(x) for x in v):
            raise self.error(key, expected, v)
        a = np.asarray(v, dtype=np.float64)
        if positive and not np.all(a > 0):
            raise self.error(key, expected, v)
        return a

    def points(self, key: str, default: Any = REQUIRED, *, min_len: int = 2) -> np.ndarray | None:
        v = self.raw(key, default)
        if v is None:
            return None
        expected = f"a list of at least {min_len} [x, y] points (metres)"
        if (
            not isinstance(v, list)
            or len(v) < min_len
            or not all(
                isinstance(p, (list, tuple)) and len(p) == 2 and all(_is_num(x) for x in p)
                for p in v
            )
        ):
            raise self.error(
                key, expected, v if not isinstance(v, list) or len(v) < 6 else f"{len(v)} items"
            )
        return np.asarray(v, dtype=np.float64)

    def range2(self, key: str, default: Any = REQUIRED, *, lo: float | None = None,
               hi: float | None = None) -> tuple[float, float]:
        """[low, high] (or one number meaning low == high)."""
        v = self.raw(key, default)
        if _is_num(v):
            v = [v, v]
        ok = (isinstance(v, (list, tuple)) and len(v) == 2 and all(_is_num(x) for x in v)
              and v[0] <= v[1] and (lo is None or v[0] >= lo) and (hi is None or v[1] <= hi))
        if not ok:
            bound = (f" >= {lo}" if lo is not None else "") + (f", high <= {hi}" if hi is not
                                                               None else "")
            raise self.error(key, f"a number or [low, high] with low <= high{bound}", v)
        return float(v[0]), float(v[1])


def _is_num(x: object) -> bool:
    """A finite number within ±MAX_NUMBER (coordinates, lengths, speeds of a scenario)."""
    return (isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
            and abs(x) <= MAX_NUMBER)


# --------------------------------------------------------------------------------------------
# config_from_dict: a mapping read into a typed frozen dataclass
# --------------------------------------------------------------------------------------------
class OutOfRange(ValueError):
    """A field value outside its allowed range (raised by __post_init__)."""

    def __init__(self, field: str, expected: str, got: Any) -> None:
        self.field, self.expected, self.got = field, expected, got
        super().__init__(f"{field}: expected {expected}, got {got!r}")


def need(ok: bool, field: str, expected: str, got: Any) -> None:
    """A dataclass's range check (in its __post_init__): OutOfRange unless `ok`."""
    if not ok:
        raise OutOfRange(field, expected, got)


def coerce(value: Any, hint: Any, field: str, where: str) -> Any:
    """Check one YAML value against a field's type hint; return it in the field's type."""
    args = typing.get_args(hint)
    if type(None) in args:  # Optional[X]
        if value is None:
            return None
        hint = next(a for a in args if a is not type(None))
        args = typing.get_args(hint)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value):
            raise ConfigError(where, field, "a finite number", value)
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(where, field, "an integer", value)
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(where, field, "true or false", value)
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(where, field, "a string", value)
        return value
    if typing.get_origin(hint) is tuple:
        n = len(args)
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise ConfigError(where, field, f"a list of {n} numbers", value)
        return tuple(coerce(v, a, field, where) for v, a in zip(value, args, strict=False))
    raise TypeError(f"unsupported config type {hint!r} for {field}")  # programming error


def config_from_dict(cls: Any, d: object, where: str, prefix: str) -> Any:
    """`cls(**d)` with every key a field of the dataclass `cls` and every value of its field's
    type (missing fields take the defaults); ConfigError naming `where` and `prefix.field`."""
    if d is None:
        d = {}
    if not isinstance(d, dict):
        raise ConfigError(where, prefix, "a mapping of fields", d)
    hints = typing.get_type_hints(cls)
    known = [f.name for f in fields(cls)]
    kw = {}
    for key, value in d.items():
        if key not in hints:
            raise ConfigError(where, f"{prefix}.{key}", f"one of the known fields {known}", key)
        kw[key] = coerce(value, hints[key], f"{prefix}.{key}", where)
    try:
        return cls(**kw)
    except OutOfRange as e:
        raise ConfigError(where, f"{prefix}.{e.field}", e.expected, e.got) from None
