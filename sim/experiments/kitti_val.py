"""Scoring on KITTI val, as the experiments share it: the val sequences a detector has files
for (val_sequences), one folder scored by `robmot eval` with one KittiEvaluation a process
(eval_job, the summary's KEEP columns), the matching gate of the D_t estimates (GATE_M), and
the reports' number formats (pct, delta), which take percent: eval_record converts a record
of eval_job (sim.metrics' fractions) once, with sim.metrics.units."""
from __future__ import annotations

from sim.kitti.evaluate import KittiEvaluation
from sim.kitti.splits import VAL
from sim.metrics.units import UNITS, in_percent

KEEP = ("HOTA", "DetA", "AssA", "AssRe", "LocA", "MOTA", "MOTP", "IDSW", "Frag", "MT", "PT",
        "ML", "IDF1", "FP", "FN", "TP")
GATE_M = 2.0      # [m] BEV centre distance of a matched pair, as `robmot calibrate` matches


def val_sequences(detector: str) -> tuple[str, ...]:
    """KITTI val; CasA's files lack sequence 0019, so CasA is scored on the other ten."""
    return tuple(s for s in VAL if not (detector == "casa" and s == "0019"))


_EVAL = None


def _evaluation():
    global _EVAL
    if _EVAL is None:
        _EVAL = KittiEvaluation(split="val")
    return _EVAL


def eval_job(folder: str, seqs: list, by_range: bool, three_d: bool = False) -> dict:
    """Score one folder on its sequences: the record's summary, by_range and measures (and
    with three_d, AB3DMOT's 3D evaluation: "eval3d")."""
    r = _evaluation().evaluate(folder, seqs, by_range=by_range)
    c = r.combined
    out = {"summary": {k: c.summary[k] for k in KEEP}, "by_range": c.by_range,
           "measures": c.measures}
    if three_d:
        from sim.kitti.eval3d import evaluate_folder_3d  # start-up: loads sim.kitti.eval3d

        r3 = evaluate_folder_3d(folder, sequences=seqs, missing="empty")
        out["eval3d"] = {**{t: {k: v[k] for k in ("sAMOTA", "AMOTA", "AMOTP", "MOTA", "IDSW")}
                            for t, v in r3.by_threshold.items()}, "HOTA": r3.hota["HOTA"]}
    return out


def eval_record(rec: dict) -> dict:
    """An eval_job record (or a record holding one) with its rates in percent (summary,
    by_range, measures' id_kept_after_gap, eval3d), as the experiments' results files hold it."""
    return in_percent(rec)


def records_in_percent(data: dict, keys=("runs",)) -> dict:
    """A results.json of kitti_real or range_dt written before rates were percent, its lists
    of records (`keys`) converted and the `units` field stated."""
    return {**data, **{k: [eval_record(r) for r in data[k]] for k in keys},
            "units": dict(UNITS)}


def pct(v) -> str:
    """A rate in percent, 2 decimals ("–" for None)."""
    return "–" if v is None else f"{v:.2f}"


def delta(a, b, pct=True) -> str:
    """a − b of two rates in percent (points, 2 decimals, signed), or of two counts."""
    if a is None or b is None:
        return "–"
    if not pct:
        return f"{int(a - b):+d}"
    return f"{round(a - b, 2) + 0.0:+.2f}"
