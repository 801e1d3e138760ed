"""A study's results table as plain rows, with its column groups and the derived columns the
report groups by (series label, D_t / validity flags, resolved tracker switches).

The table is DIR/results.parquet (sim/study/table.py documents its columns). When its schema
metadata names the column groups they are used; otherwise (a table written by another tool)
they are inferred: the id columns, `wall_s`, metric columns (known metric names and every
`METRIC@BIN`), and every other column is a parameter.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, fields
from pathlib import Path

from sim.base.errors import UserError

ID_COLUMNS = ("run_id", "study", "scenario", "tracker", "seed")
TABLE_FILE = "results.parquet"
STUDY_FILE = "study.yaml"
KNOWN_METRICS = ("HOTA", "DetA", "AssA", "MOTA", "MOTP", "IDSW", "IDF1", "MT", "ML", "FP",
                 "FN", "Frag", "drift_mean_m", "drift_max_m", "drift_at_reappearance_m",
                 "drift_coverage", "reid_rate", "ghost_tracks_confirmed",
                 "ghost_frames_reported", "confirm_latency_frames", "legit_never_confirmed",
                 "n_occlusion_episodes", "hidden_frames")
SWITCH_PREFIX = "tracker.set."
SERIES = "series"          # derived column: tracker name plus its non-default switches


@dataclass
class Results:
    rows: list[dict]
    params: list[str]
    metrics: list[str]
    bins: list[str]
    study: str
    study_dir: Path
    study_spec: dict = field(default_factory=dict)   # DIR/study.yaml parsed ({} if absent)
    unavailable: dict = field(default_factory=dict)  # {tracker: {metric: why it is null}}

    def has(self, col: str) -> bool:
        return any(_present(r.get(col)) for r in self.rows)

    def values(self, col: str, rows: list[dict] | None = None) -> list:
        vals = {r.get(col) for r in (self.rows if rows is None else rows)}
        vals.discard(None)
        return sorted(vals, key=_sort_key)

    def varies(self, col: str) -> bool:
        return len(self.values(col)) >= 2

    def where(self, **eq) -> list[dict]:
        return [r for r in self.rows if all(r.get(k) == v for k, v in eq.items())]


def _present(v) -> bool:
    return v is not None and not (isinstance(v, float) and math.isnan(v))


def _sort_key(v):
    return (
        (0, v, "") if isinstance(v, (int, float)) and not isinstance(v, bool) else (1, 0, str(v))
    )


def load_results(study_dir) -> Results:
    """Read DIR/results.parquet; a missing folder or table, or an empty one, is a UserError."""
    d = Path(study_dir)
    if not d.is_dir():
        raise UserError(f"{d}: no such study folder (expected the --out folder of `robmot study`)")
    path = d / TABLE_FILE
    if not path.is_file():
        raise UserError(f"{d}: no {TABLE_FILE} in this folder (has `robmot study` finished "
                        "any run here?)")
    import pyarrow.parquet as pq  # optional: pyarrow (the testbed extra)

    try:
        table = pq.read_table(path, use_threads=False)   # see sim/io/kitti/parse._parse_fast
    except Exception as exc:   # pyarrow raises several types for a damaged file
        raise UserError(f"{path}: not a readable Parquet table ({exc})") from None
    from sim.study.table import current_units  # start-up: loads numpy, yaml, tqdm

    table = current_units(table, str(path))    # a table written before: rates to percent
    if table.num_rows == 0:
        raise UserError(f"{path}: the results table has no rows (no finished runs)")
    missing = [c for c in ("scenario", "tracker", "seed") if c not in table.column_names]
    if missing:
        raise UserError(f"{path}: expected the columns {', '.join(missing)} "
                        "(a results table of `robmot study`)")
    params, metrics, bins = _groups(table)
    rows = [{k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()}
            for r in table.to_pylist()]
    meta = table.schema.metadata or {}
    study = meta.get(b"robmot.study", b"").decode() or (rows[0].get("study") or d.name)
    from sim.study.table import unavailable_reasons  # start-up: loads numpy, yaml, tqdm

    res = Results(rows=rows, params=params, metrics=metrics, bins=bins, study=study,
                  study_dir=d, study_spec=_study_spec(d), unavailable=unavailable_reasons(table))
    add_derived(res)
    return res


def _groups(table) -> tuple[list[str], list[str], list[str]]:
    meta = table.schema.metadata or {}
    cols = table.column_names
    if b"robmot.columns" in meta:
        g = json.loads(meta[b"robmot.columns"])
        return (list(g.get("params", [])), [m for m in g.get("metrics", []) if m in cols],
                list(g.get("range_bins", [])))
    metrics = [c for c in cols if c in KNOWN_METRICS or "@" in c]
    params = [c for c in cols if c not in ID_COLUMNS and c not in metrics and c != "wall_s"]
    bins = list(dict.fromkeys(m.split("@", 1)[1] for m in metrics if "@" in m))
    return params, metrics, bins


def _study_spec(d: Path) -> dict:
    import yaml  # optional: yaml (the testbed extra)

    p = d / STUDY_FILE
    from sim.io.files import safe_load  # start-up: loads numpy

    try:
        data = safe_load(p.read_text(encoding="utf-8")) if p.is_file() else None
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return {}
    return data if isinstance(data, dict) else {}


# --------------------------------------------------------------------------------------------
# derived columns
# --------------------------------------------------------------------------------------------
def switch_defaults() -> dict:
    """TrackerConfig's default value of every field (what a null `tracker.set.X` means)."""
    # imported here, not at the top: start-up (loads numpy)
    from robmot.config import TrackerConfig

    return {f.name: f.default for f in fields(TrackerConfig)}


def switch_columns(res: Results) -> list[str]:
    return [p for p in res.params if p.startswith(SWITCH_PREFIX)]


def add_derived(res: Results) -> None:
    """Resolve null switches to the tracker's default, and label each row's series: the tracker
    name, plus every tracker switch that differs from its default."""
    defaults = switch_defaults()
    switches = switch_columns(res)
    for r in res.rows:
        changed = []
        for col in switches:
            name = col[len(SWITCH_PREFIX):]
            if r.get(col) is None and name in defaults:
                r[col] = defaults[name]           # the scenario's own (default) value applies
            if name in defaults and r.get(col) != defaults[name]:
                changed.append(f"{name}={_fmt_value(r[col])}")
        r[SERIES] = r["tracker"] + (" · " + ", ".join(changed) if changed else "")
        r["dt_on"] = _flag(r, "robmot-no-dt", "use_dt_noise")
        r["validity_on"] = _flag(r, "robmot-no-validity", "use_validity")


def _flag(r: dict, off_tracker: str, field_name: str) -> bool | None:
    """True/False when the row is RobMOT with the mechanism on/off; None for other trackers."""
    if r["tracker"] == off_tracker:
        return False
    if r["tracker"] != "robmot" and not r["tracker"].startswith("robmot-"):
        return None
    v = r.get(SWITCH_PREFIX + field_name)
    return bool(v) if isinstance(v, bool) else True


def _fmt_value(v) -> str:
    if isinstance(v, float) and v.is_integer():
        return str(int(v))
    return str(v)
