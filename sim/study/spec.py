"""Study files: a declarative sweep over scenario × tracker × parameters × seeds.

    name: dt_ablation                        # required; the `study` column of the results
    description: what the study measures     # optional
    scenarios: [parked_drift, prolonged_occlusion]   # names in scenarios/ or paths (a relative
                                             # path is looked up beside the study file first)
    trackers: [robmot, robmot-no-dt]         # tracker names (built-in, or your own as
                                             # package.module:factory); default: each
                                             # scenario's own tracker.name
    seeds: {count: 5, start: 0}              # or a list [0, 3, 7], or one integer;
                                             # default: each scenario's own seed
    grid:                                    # cartesian product of value lists, keys are the
      noise.sigma_scale: [0.5, 1, 2, 4]      # dotted override paths of `robmot run --set`
      noise.profile: [casa, pvrcnn]
      # tracker.set.max_age: [2, 5, 30]      # a tracker's own setting (every listed tracker
                                             # must take it: docs/trackers.md)
    list:                                    # explicit points; with a grid, every grid point
      - {tracker.set.association: greedy}    # is combined with every list point (grid × list)
      - {tracker.set.association: hungarian}
    set: {duration: 20}                      # fixed overrides for every run
    couple: {noise.profile: tracker.preset}  # copy a parameter's value into another key (or a
                                             # list of keys) in every run: a detector-profile
                                             # sweep runs with the matching tracker preset

Expansion order (deterministic): scenarios (as listed) → grid points (product in the file's
key order, the last key varying fastest) → list points → trackers → seeds. `seed` and
`tracker.name` are not parameters (use `seeds:` and `trackers:`); a key may appear in only
one of grid / list / set / couple targets.

Every run's scenario is built and validated on load — a wrong study raises ONE ConfigError
naming the study file and its field (e.g. `grid.noise.sigma_scale`), and nothing runs.

run_id: the first 16 hex digits of sha256 over the canonical JSON of {scenario name, the
scenario file's parsed content, tracker, the run's overrides (sorted; 1.0 hashes as 1),
seed}. It does not depend on the order of keys in the study file, on the study's name, or on
comments; it changes when the scenario file's content changes (its old results are then not
reused on resume).
"""
from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from sim.base.errors import ConfigError, UserError
from sim.base.fields import MAX_SEED, Fields
from sim.base.paths import REPO_ROOT
from sim.io.files import read_yaml_file
from sim.run.scenario import apply_override, load_scenario, resolve_path, scenario_from_dict
from sim.trackers import TRACKERS, uses_robmot_config
from sim.trackers import entry as tracker_entry

_TOP_KEYS = ("name", "description", "scenarios", "trackers", "seeds", "grid", "list", "set",
             "couple")
MAX_RUNS = 100_000   # runs of one study, checked before expanding (a typo'd grid is one line)
RESERVED = {"seed": "seeds", "tracker.name": "trackers"}   # key -> the study field to use


@dataclass(frozen=True)
class Run:
    """One run of a study: a scenario file with overrides, a tracker and a seed."""

    run_id: str
    study: str
    scenario: str                 # the scenario's name (its file's `name:` after overrides)
    scenario_key: str             # key into Study.scenario_files (the entry as written)
    tracker: str
    seed: int
    params: tuple[tuple[str, Any], ...]   # (dotted key, value) in the study's column order

    def overrides(self) -> dict:
        return dict(self.params)


@dataclass(frozen=True, eq=False)
class ScenarioFile:
    where: str                    # the file's path (for messages)
    raw: dict                     # its parsed mapping, before overrides


@dataclass(frozen=True, eq=False)
class Study:
    name: str
    description: str
    where: str                                  # the study file
    text: str                                   # the study file's text (copied into DIR)
    scenario_files: dict[str, ScenarioFile]     # entry as written -> file
    param_keys: tuple[str, ...]                 # every parameter column, in order
    runs: tuple[Run, ...] = field(repr=False)


# --------------------------------------------------------------------------------------------
# loading
# --------------------------------------------------------------------------------------------
def load_study(path, *, trackers=None, tracker_set=None) -> Study:
    """Read, validate and expand a study file (see the module docstring). `trackers` (a list
    of names) replaces the file's `trackers:`; `tracker_set` ({setting: value}) adds
    `tracker.set.<setting>` to its `set:` (`robmot study --tracker/--tracker-set`)."""
    path = Path(path)
    known = sorted(p.stem for p in (REPO_ROOT / "scenarios" / "studies").glob("*.yaml"))
    data, text = read_yaml_file(path, "an existing study file (studies in scenarios/studies: "
                                      f"{', '.join(known) or 'none'})")
    if trackers or tracker_set:
        data = dict(data) if isinstance(data, dict) else data
        if isinstance(data, dict):
            if trackers:
                data["trackers"] = list(trackers)
            if tracker_set:
                fixed = dict(data.get("set") or {})
                fixed.update({f"tracker.set.{k}": v for k, v in tracker_set.items()})
                data["set"] = fixed
            text = yaml.safe_dump(data, sort_keys=False)
    return study_from_dict(data, where=str(path), text=text, base_dir=path.parent)


def study_from_dict(data, *, where: str = "<study>", text: str | None = None,
                    base_dir: Path | None = None) -> Study:
    if not isinstance(data, dict):
        raise ConfigError(where, "<top level>", "a mapping of study fields")
    f = Fields(data, where, "", _TOP_KEYS)
    name = f.string("name")
    if not name.strip():
        raise f.error("name", "a non-empty string", name)
    files = _scenario_files(f, base_dir)
    trackers = _trackers(f)
    seeds = _seeds(f)
    points, param_keys = _points(f)
    total = len(files) * len(points) * len(trackers) * len(seeds)
    if total > MAX_RUNS:
        raise ConfigError(where, "<study>", f"at most {MAX_RUNS:,} runs, got {total:,} "
                          f"({len(files)} scenarios × {len(points):,} parameter points × "
                          f"{len(trackers)} trackers × {len(seeds):,} seeds)")
    runs = _expand(f, name, files, trackers, seeds, points, param_keys)
    return Study(name=name, description=f.string("description", "").strip(), where=where,
                 text=text if text is not None else yaml.safe_dump(data, sort_keys=False),
                 scenario_files=files, param_keys=param_keys, runs=tuple(runs))


def _scenario_files(f: Fields, base_dir: Path | None) -> dict[str, ScenarioFile]:
    entries = f.items("scenarios")
    if not entries:
        raise f.error("scenarios", "a non-empty list of scenario names or files")
    files: dict[str, ScenarioFile] = {}
    for i, entry in enumerate(entries):
        fld = f"scenarios[{i}]"
        if not isinstance(entry, str) or not entry.strip():
            raise ConfigError(f.where, fld, "a scenario name or file path", entry)
        if entry in files:
            raise ConfigError(f.where, fld, "each scenario listed once", entry)
        path = resolve_path(entry)
        if base_dir is not None and not path.is_absolute() and (base_dir / path).is_file():
            path = base_dir / path
        try:
            s = load_scenario(path)
        except ConfigError as exc:
            raise ConfigError(f.where, fld, f"a valid scenario file ({exc})") from None
        files[entry] = ScenarioFile(where=str(path), raw=s.raw)
    return files


def _trackers(f: Fields) -> list[str | None]:
    if not f.has("trackers"):
        return [None]                      # each scenario's own tracker.name
    names = f.items("trackers")
    if not names:
        raise f.error("trackers", "a non-empty list of tracker names")
    for i, t in enumerate(names):
        try:
            tracker_entry(t)
        except UserError as exc:
            raise ConfigError(f.where, f"trackers[{i}]", f"a tracker that loads ({exc})",
                              t) from None
    if len(set(names)) != len(names):
        raise f.error("trackers", "distinct tracker names", names)
    return list(names)


def _seeds(f: Fields) -> list[int | None]:
    if not f.has("seeds"):
        return [None]                      # each scenario's own seed
    v = f.raw("seeds")
    if isinstance(v, dict):
        g = f.sub("seeds", ("count", "start"))
        count = g.number("count", lo=1, hi=MAX_RUNS, integer=True)
        start = g.number("start", 0, lo=0, hi=MAX_SEED - count + 1, integer=True)
        return list(range(start, start + count))
    seeds = [v] if isinstance(v, int) and not isinstance(v, bool) else v
    expected = (f"an integer from 0 to {MAX_SEED} (2**63 - 1), a list of distinct such "
                "integers, or {count: N, start: S}")
    if (not isinstance(seeds, list) or not seeds
            or not all(isinstance(s, int) and not isinstance(s, bool) and 0 <= s <= MAX_SEED
                       for s in seeds)
            or len(set(seeds)) != len(seeds)):
        raise f.error("seeds", expected, v)
    return list(seeds)


# --------------------------------------------------------------------------------------------
# parameter points: grid × list, plus set and couple
# --------------------------------------------------------------------------------------------
def _key_ok(f: Fields, fld: str, key) -> str:
    if not isinstance(key, str) or not key.strip() or any(not p for p in key.split(".")):
        raise ConfigError(f.where, fld, "a dotted override key, e.g. noise.sigma_scale", key)
    if key in RESERVED:
        raise ConfigError(f.where, fld, f"not '{key}' (use the study's `{RESERVED[key]}:` field)")
    return key


def _points(f: Fields):
    """The parameter points, each a list of (key, value, origin field), and the column order."""
    origin: dict[str, str] = {}    # key -> the study field that sets it (for errors)

    def claim(key, fld):
        if key in origin and origin[key] != fld:
            raise ConfigError(f.where, fld, f"a key set in one place only ('{key}' is also "
                                            f"set by {origin[key]})")
        origin[key] = fld

    fixed = []
    for key, value in f.mapping("set", {}).items():
        fld = f"set.{_key_ok(f, 'set', key)}"
        claim(key, fld)
        fixed.append((key, value, fld))

    axes = []
    for key, values in f.mapping("grid", {}).items():
        fld = f"grid.{_key_ok(f, 'grid', key)}"
        if not isinstance(values, list) or not values:
            raise ConfigError(f.where, fld, "a non-empty list of values", values)
        if len({_canon(v) for v in values}) != len(values):
            raise ConfigError(f.where, fld, "distinct values", values)
        claim(key, fld)
        axes.append([(key, v, fld) for v in values])

    listed = []
    for i, point in enumerate(f.items("list", [])):
        if not isinstance(point, dict) or not point:
            raise ConfigError(f.where, f"list[{i}]", "a non-empty mapping of key: value", point)
        items = []
        for key, value in point.items():
            fld = f"list[{i}].{_key_ok(f, f'list[{i}]', key)}"
            if key in origin and origin[key] != "list":
                claim(key, fld)          # raises: the key is in grid or set already
            origin.setdefault(key, "list")
            items.append((key, value, fld))
        listed.append(items)

    couples = _couples(f, origin)
    n_points = math.prod(len(a) for a in axes) * max(1, len(listed))
    if n_points > MAX_RUNS:
        raise ConfigError(f.where, "grid", f"at most {MAX_RUNS:,} parameter points, got "
                          f"{n_points:,} (" + " × ".join(str(len(a)) for a in axes)
                          + (f" × {len(listed)} list points" if listed else "") + ")")
    grid_points = [list(p) for p in itertools.product(*axes)] if axes else [[]]
    points = []
    for g in grid_points:
        for extra in (listed or [[]]):
            base = fixed + g + extra
            points.append(base + _coupled(base, couples))
    # columns: swept keys first (grid, list), then couple targets, then fixed ones
    keys = list(dict.fromkeys([a[0][0] for a in axes] + [k for p in listed for k, _, _ in p]
                              + [t for _, targets in couples for t in targets]
                              + [k for k, _, _ in fixed]))
    return points, tuple(keys)


def _couples(f: Fields, origin: dict) -> list[tuple[str, list[str]]]:
    out = []
    for src, targets in f.mapping("couple", {}).items():
        fld = f"couple.{_key_ok(f, 'couple', src)}"
        if src not in origin:
            raise ConfigError(f.where, fld, "a key set by grid, list or set (the value to copy)")
        targets = [targets] if isinstance(targets, str) else targets
        if not isinstance(targets, list) or not targets:
            raise ConfigError(f.where, fld, "a dotted key or a list of dotted keys", targets)
        for t in targets:
            _key_ok(f, fld, t)
            if t in origin:
                raise ConfigError(f.where, fld, f"a key set in one place only ('{t}' is also "
                                                f"set by {origin[t]})")
            origin[t] = fld
        out.append((src, list(targets)))
    return out


def _coupled(point, couples):
    values = {k: v for k, v, _ in point}
    return [(t, copy.deepcopy(values[src]), f"couple.{src}")
            for src, targets in couples if src in values for t in targets]


# --------------------------------------------------------------------------------------------
# expansion
# --------------------------------------------------------------------------------------------
def _expand(f, study_name, files, trackers, seeds, points, param_keys) -> list[Run]:
    order = {k: i for i, k in enumerate(param_keys)}
    runs, seen = [], {}
    # a point is validated with each tracker's kind: tracker.set holds TrackerConfig fields
    # for RobMOT's kind, a plugin's own settings otherwise (one build per kind and point)
    kinds = {t: ("robmot" if uses_robmot_config(t) else t) for t in trackers if t is not None}
    for entry, sf in files.items():
        file_hash = _digest(sf.raw)
        for point in points:
            scenario = _validate_point(f.where, entry, sf, point, tracker=trackers[0])
            if any(k == "tracker.set" or k.startswith("tracker.set.") for k, _, _ in point):
                done = {kinds.get(trackers[0])}
                for t, kind in kinds.items():
                    if kind not in done:
                        done.add(kind)
                        _validate_point(f.where, entry, sf, point, tracker=t)
            params = tuple(sorted(((k, v) for k, v, _ in point), key=lambda kv: order[kv[0]]))
            for tracker in trackers:
                tname = tracker if tracker is not None else scenario.tracker_name
                if tname not in TRACKERS:   # a scenario's own tracker, unknown here
                    raise ConfigError(f.where, "trackers", "registered tracker names", tname)
                for seed in seeds:
                    s = seed if seed is not None else scenario.seed
                    rid = run_id(scenario.name, file_hash, tname, dict(params), s)
                    if rid in seen:
                        raise ConfigError(f.where, _where_of(point) or "list",
                                          "distinct runs (two points give the same run: "
                                          f"{seen[rid]} and {dict(params)})")
                    seen[rid] = dict(params)
                    runs.append(Run(rid, study_name, scenario.name, entry, tname, s, params))
    return runs


def _where_of(point) -> str | None:
    return next((fld.split(".")[0] for _, _, fld in point if fld.startswith("list[")), None)


def _validate_point(where: str, entry: str, sf: ScenarioFile, point, tracker=None):
    """Build the scenario with this point's overrides (and `tracker` as its tracker.name);
    its errors name the study's field."""
    data = copy.deepcopy(sf.raw)
    try:
        for key, value, _fld in point:
            apply_override(data, key, value, where=sf.where)
        if tracker is not None:
            apply_override(data, "tracker.name", tracker, where=sf.where)
        return scenario_from_dict(data, where=sf.where)
    except ConfigError as exc:
        bad = exc.field.replace("[", ".").replace("]", "")
        for key, value, fld in point:
            if bad == key or bad.startswith(key + ".") or key.startswith(bad + "."):
                raise ConfigError(where, fld, f"{exc.expected} (scenario {entry}, field "
                                              f"'{exc.field}')", value) from None
        raise ConfigError(where, "scenarios", f"overrides that make a valid scenario "
                                              f"({entry}: {exc})") from None


def build_scenario(sf: ScenarioFile, run: Run):
    """The run's Scenario: the scenario file's mapping + the run's overrides, seed, tracker."""
    data = copy.deepcopy(sf.raw)
    for key, value in run.params:
        apply_override(data, key, value, where=sf.where)
    data["seed"] = run.seed
    apply_override(data, "tracker.name", run.tracker, where=sf.where)
    return scenario_from_dict(data, where=sf.where)


def truth_identity(study: Study, run: Run) -> str:
    """What the truth cache keys on, before the source is built: runs with the same identity
    share one simulated truth. Approximated from the raw mapping + overrides (source, dt,
    duration and seed); a finer key only costs a cache hit."""
    sf = study.scenario_files[run.scenario_key]
    data = copy.deepcopy(sf.raw)
    for key, value in run.params:
        apply_override(data, key, value, where=sf.where)
    return _digest({"source": data.get("source"), "dt": data.get("dt"),
                    "duration": data.get("duration"), "seed": run.seed})


# --------------------------------------------------------------------------------------------
# run ids
# --------------------------------------------------------------------------------------------
def run_id(scenario: str, scenario_hash: str, tracker: str, overrides: dict, seed: int) -> str:
    blob = {"scenario": scenario, "scenario_file": scenario_hash, "tracker": tracker,
            "overrides": {k: overrides[k] for k in sorted(overrides)}, "seed": int(seed)}
    return _digest(blob)[:16]


def _digest(obj) -> str:
    return hashlib.sha256(_canon(obj).encode()).hexdigest()


def _canon(obj) -> str:
    return json.dumps(_normal(obj), sort_keys=True, separators=(",", ":"), default=str)


def _normal(x):
    """Integral floats hash as ints: sigma_scale 1 and 1.0 are the same run."""
    if isinstance(x, float) and math.isfinite(x) and x.is_integer():
        return int(x)
    if isinstance(x, dict):
        return {str(k): _normal(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_normal(v) for v in x]
    return x
