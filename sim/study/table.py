"""The results of a study: one JSON file per finished run, and one tidy Parquet table.

Layout of a study folder DIR:

    DIR/study.yaml              the study file as it was run (its text)
    DIR/results.d/<run_id>.json one record per finished run (written atomically as it arrives)
    DIR/errors.d/<run_id>.txt   the traceback of a run that failed (retried on the next start)
    DIR/results.parquet         the table, rebuilt from results.d at the end of every start
    DIR/runs/<run_id>/          run folders, only with --keep-runs

Table: one row per run, in the study's expansion order (not completion order), so the same
study gives the same table on any executor. Columns, in this order:

    run_id    string   16 hex digits (sim.study.spec.run_id)
    study     string   the study's name
    scenario  string   the scenario's name
    tracker   string   the tracker's registry name (robmot, robmot-no-dt, oracle, ...)
    seed      int64    the run's root seed
    <param>   every swept or fixed parameter, named by its dotted override key exactly as in
              the study file (`noise.sigma_scale`, `tracker.set.use_dt_noise`, `duration`),
              including `couple` targets (`tracker.preset`). A run that does not set a key
              (a `list:` point without it) has null there: the scenario's own value applies.
              Types: bool, int64, float64 (ints and floats mixed) or string; list or mapping
              values are stored as their JSON text.
    <metric>  every scalar of metrics.json's `summary` under its own name: HOTA, DetA, AssA,
              MOTA, MOTP, IDSW, IDF1, MT, ML, FP, FN, drift_mean_m, drift_max_m, reid_rate,
              ghost_tracks_confirmed, ghost_frames_reported, confirm_latency_frames, ...
              Counts are int64, rates and distances float64.
    <metric>@<bin>  the same metric in one range bin of `by_range` (`MOTA@0-30`,
              `MOTA@30-50`, `MOTA@50-inf`), metric by metric, bins in the file's order.
    wall_s    float64  seconds the run took in its worker (the only column that differs
              between two executions of the same study)

Rates (HOTA, MOTA, IDF1, reid_rate, ...) are in percent, 0-100 (sim.metrics.units); the
schema metadata key `robmot.units` says so ({"rates": "percent"}), and so does each record's
`units` field. A record or table without it was written before rates were percent (fractions):
read_records and read_table convert it when they read it.
Nulls stay null (a metric undefined for a run, e.g. reid_rate without re-appearances); a
metric column that is null in every row is float64. The Parquet schema metadata key
`robmot.columns` holds JSON {"id": [...], "params": [...], "metrics": [...],
"range_bins": [...]} naming each group, `robmot.study` the study's name, and, when some
tracker did not give the Tracks fields a metric needs, `robmot.unavailable` {tracker: {metric:
why}} (a run record's `unavailable`, from its metrics.json).
"""
from __future__ import annotations

import json
from pathlib import Path

from sim.base.errors import ConfigError
from sim.io.files import atomic_file, write_atomic  # noqa: F401  (write_atomic: re-exported)

ID_COLUMNS = ("run_id", "study", "scenario", "tracker", "seed")
RESULTS_DIR = "results.d"
ERRORS_DIR = "errors.d"
TABLE_FILE = "results.parquet"


def _scalar(v) -> bool:
    return v is None or isinstance(v, (bool, int, float, str))


def flatten_metrics(metrics: dict | None) -> dict:
    """metrics.json → {metric: value, 'metric@bin': value}; non-scalar entries are left out."""
    out: dict = {}
    summary = (metrics or {}).get("summary") or {}
    for k, v in summary.items():
        if _scalar(v):
            out[k] = v
    by_range = (metrics or {}).get("by_range") or {}
    names = list(dict.fromkeys(k for b in by_range.values() for k, v in (b or {}).items()
                               if _scalar(v)))
    for name in names:                       # metric-major: MOTA@0-30, MOTA@30-50, ...
        for bin_, values in by_range.items():
            if values and name in values:
                out[f"{name}@{bin_}"] = values[name]
    return out


# --------------------------------------------------------------------------------------------
# per-run records
# --------------------------------------------------------------------------------------------
def write_record(out_dir: Path, record: dict) -> None:
    """DIR/results.d/<run_id>.json: the record with its rates in percent and `units` stated
    (execute_run's record holds sim.metrics' fractions; sim.metrics.units)."""
    # allow_nan: a NaN metric survives the round trip (Python's json reads it back)
    write_atomic(Path(out_dir) / RESULTS_DIR / f"{record['run_id']}.json",
                 json.dumps(record_for_output(record), sort_keys=False) + "\n")


def record_for_output(record: dict) -> dict:
    """A record as results.d holds it: rates in percent, {"units": ...} after "metrics"."""
    from sim.metrics.units import UNITS, read_flat  # start-up: loads numpy, scipy, numba

    if record.get("units") == UNITS:
        return record
    out = {}
    for k, v in record.items():
        if k == "units":
            continue
        out[k] = read_flat(v, None) if k == "metrics" else v
        if k == "metrics":
            out["units"] = dict(UNITS)
    return out


def read_records(out_dir: Path, bad: dict | None = None) -> dict[str, dict]:
    """run_id → record, for every valid record in DIR/results.d. An unreadable or invalid
    one (record_problem) is not finished: it is left out, so the run is done again, and
    put in `bad` (run_id → why) when given."""
    folder = Path(out_dir) / RESULTS_DIR
    out = {}
    for p in sorted(folder.glob("*.json")) if folder.is_dir() else ():
        try:
            rec = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            problem = f"not readable JSON ({exc})"
        else:
            problem = record_problem(rec, p.stem)
        if problem is None:
            out[p.stem] = record_for_output(rec)   # a record written before: fractions
        elif bad is not None:
            bad[p.stem] = problem
    return out


def record_problem(rec, run_id: str) -> str | None:
    """Why a results.d record is not a finished run's, else None: every field of the
    layout with its type, every metric a number, true/false or null (one string among
    numbers would turn the whole table column into strings)."""
    if not isinstance(rec, dict):
        return "not a JSON object"
    if rec.get("run_id") != run_id:
        return f"run_id {rec.get('run_id')!r} differs from the file name"
    for key, kind in (("study", str), ("scenario", str), ("tracker", str), ("seed", int),
                      ("params", dict), ("metrics", dict)):
        if not isinstance(rec.get(key), kind) or isinstance(rec.get(key), bool):
            return f"field '{key}': expected {kind.__name__}, got {rec.get(key)!r:.60}"
    for k, v in rec["metrics"].items():
        if not (v is None or isinstance(v, (bool, int, float))):
            return f"metric '{k}': expected a number, true/false or null, got {v!r:.60}"
    wall = rec.get("wall_s")
    if not (wall is None or (isinstance(wall, (int, float)) and not isinstance(wall, bool))):
        return f"field 'wall_s': expected a number, got {wall!r:.60}"
    from sim.metrics.units import UNITS  # start-up: loads numpy, scipy, numba

    if rec.get("units", UNITS) != UNITS:       # absent: written before, rates as fractions
        return f"field 'units': expected {UNITS!r}, got {rec.get('units')!r:.60}"
    un = rec.get("unavailable", {})
    if not (isinstance(un, dict) and all(isinstance(k, str) and isinstance(v, str)
                                         for k, v in un.items())):
        return f"field 'unavailable': expected {{metric: reason}}, got {un!r:.60}"
    return None


# --------------------------------------------------------------------------------------------
# the table
# --------------------------------------------------------------------------------------------
def build_table(study, records: dict[str, dict]):
    """The study's table from its records (runs without a record are left out)."""
    import pyarrow as pa  # start-up time: ~0.7 s to import, only the table needs it

    rows = [records[r.run_id] for r in study.runs if r.run_id in records]
    params = list(study.param_keys)
    metrics = list(dict.fromkeys(k for rec in rows for k in rec["metrics"]))
    summary = [m for m in metrics if "@" not in m]
    present = {m for m in metrics if "@" in m}
    bins = list(dict.fromkeys(m.split("@", 1)[1] for m in metrics if "@" in m))
    names = list(dict.fromkeys(m.split("@", 1)[0] for m in metrics if "@" in m))
    ranged = [f"{n}@{b}" for n in names for b in bins if f"{n}@{b}" in present]
    cols: dict = {}
    cols["run_id"] = pa.array([r["run_id"] for r in rows], pa.string())
    cols["study"] = pa.array([r["study"] for r in rows], pa.string())
    cols["scenario"] = pa.array([r["scenario"] for r in rows], pa.string())
    cols["tracker"] = pa.array([r["tracker"] for r in rows], pa.string())
    cols["seed"] = pa.array([r["seed"] for r in rows], pa.int64())
    for k in params:
        cols[k] = _column([r["params"].get(k) for r in rows], all_null=pa.string())
    for k in summary + ranged:
        cols[k] = _column([r["metrics"].get(k) for r in rows], all_null=pa.float64())
    cols["wall_s"] = pa.array([r.get("wall_s") for r in rows], pa.float64())
    from sim.metrics.units import UNITS  # start-up: loads numpy, scipy, numba

    meta = {"robmot.study": study.name, "robmot.units": json.dumps(UNITS),
            "robmot.columns": json.dumps({"id": list(ID_COLUMNS), "params": params,
                                          "metrics": summary + ranged, "range_bins": bins})}
    why: dict[str, dict[str, str]] = {}      # tracker -> metric -> why it is null
    for r in rows:
        for m, reason in (r.get("unavailable") or {}).items():
            why.setdefault(r["tracker"], {}).setdefault(m, reason)
    if why:
        meta["robmot.unavailable"] = json.dumps(why, sort_keys=True)
    return pa.table(cols).replace_schema_metadata(meta)


def unavailable_reasons(table) -> dict[str, dict[str, str]]:
    """{tracker: {metric: why it is null}} of the metrics a tracker gave no fields for
    (metrics.json's `unavailable`); {} when every tracker gave every metric."""
    meta = table.schema.metadata or {}
    raw = meta.get(b"robmot.unavailable")
    return json.loads(raw) if raw else {}


def _column(values: list, all_null):
    """One typed column: bool, int64, float64 (int + float), string, else JSON text."""
    import pyarrow as pa  # start-up time: pyarrow costs ~0.7 s to import, only the table needs it

    present = [v for v in values if v is not None]
    if not present:
        return pa.array(values, all_null)
    if all(isinstance(v, bool) for v in present):
        return pa.array(values, pa.bool_())
    if all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        return pa.array(values, pa.int64())
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
        return pa.array([None if v is None else float(v) for v in values], pa.float64())
    if all(isinstance(v, str) for v in present):
        return pa.array(values, pa.string())
    return pa.array([None if v is None else json.dumps(v, sort_keys=True) for v in values],
                    pa.string())


def write_table(table, path: Path) -> None:
    import pyarrow.parquet as pq  # start-up time (see build_table)

    with atomic_file(path) as fh:
        pq.write_table(table, fh)


def read_table(out_dir):
    """DIR/results.parquet as a pyarrow Table (`.to_pylist()` for rows)."""
    import pyarrow.parquet as pq  # start-up time (see build_table)

    path = Path(out_dir) / TABLE_FILE
    return current_units(pq.read_table(path, use_threads=False), str(path))  # see _parse_fast


def current_units(table, where: str = TABLE_FILE):
    """A results table in the current unit: one without the `robmot.units` metadata was
    written before rates were percent (fractions), and its rate columns are converted
    (sim.metrics.units); other units are a ConfigError naming the file."""
    import pyarrow as pa  # optional: pyarrow (the testbed extra)

    from sim.metrics.units import UNITS, is_rate, to_percent  # start-up: loads numpy, scipy, numba

    meta = dict(table.schema.metadata or {})
    raw = meta.get(b"robmot.units")
    if raw is not None:
        if json.loads(raw) != UNITS:
            raise ConfigError(where, "robmot.units (schema metadata)", repr(UNITS), raw.decode())
        return table
    for i, name in enumerate(table.column_names):
        col = table.column(i)
        if is_rate(name) and pa.types.is_floating(col.type):
            table = table.set_column(i, name, pa.array([to_percent(v) for v in col.to_pylist()],
                                                       col.type))
    meta[b"robmot.units"] = json.dumps(UNITS).encode()
    return table.replace_schema_metadata(meta)


def column_groups(table) -> dict:
    """{"id": [...], "params": [...], "metrics": [...], "range_bins": [...]} of a results table."""
    meta = table.schema.metadata or {}
    return json.loads(meta[b"robmot.columns"])
