"""Study reports: Markdown with PNG figures and tables from a study's results table.

    from sim.report import write_report
    write_report("runs/flagship_dt")                                # -> runs/flagship_dt/report.md
    write_report("runs/flagship_dt", publish="reports/dt_ablation") # + README.md and PNGs there

Reads DIR/results.parquet (one row per run, sim/study/table.py) and DIR/study.yaml; writes
DIR/report.md and DIR/fig_*.png. Sections, each only when the table has what it needs (else
one line saying why it was skipped): the paper's D_t and validity ablation tables by detector
profile, tracker switches against the default, drift and re-identification vs occlusion length
(lengths measured from the sensor), a per-tracker summary, paired differences of every tracker
against the reference (the first of the study's `trackers:`; sim/report/paired.py), HOTA/MOTA
vs noise σ, MOTA and ghosts confirmed vs ghost rate, and MOTA per range bin. Statistics: mean ±
95 % t-interval over seeds (sim/report/stats.py). Drift is shown beside its coverage, and a
drift comparison at very different coverage is flagged (paired.coverage_note); a null metric
is n/a. matplotlib (Agg) is imported only while drawing.
"""
from __future__ import annotations

from pathlib import Path


def write_report(study_dir, publish=None, *, occlusion_key: str | None = None) -> Path:
    """Write DIR/report.md (+ figures); see the module docstring. Returns report.md's path."""
    # imported here, not at the top: start-up (loads numpy)
    from sim.report.report import write_report as _write

    return _write(study_dir, publish, occlusion_key=occlusion_key)


__all__ = ["write_report"]
