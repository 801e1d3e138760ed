"""Noise studies: sweeps of scenario × tracker × parameters × seeds, run on a local process
pool or on Ray, resumable, into one tidy results table.

    from sim.study import load_study, run_study
    study = load_study("scenarios/studies/smoke.yaml")     # validated and expanded
    outcome = run_study(study, "out/smoke", executor="local")
    table = read_table("out/smoke")                        # pyarrow.Table, one row per run

Modules: `spec` (study file schema, validation, expansion, run ids), `executors` (local
process pool, Ray), `driver` (resume, truth warm-up, progress), `table` (per-run records and
the Parquet table; its docstring documents the column names).
"""
from sim.study.driver import StudyOutcome, run_study
from sim.study.spec import Run, Study, load_study, study_from_dict
from sim.study.table import column_groups, read_table

__all__ = ["Run", "Study", "StudyOutcome", "column_groups", "load_study", "read_table",
           "run_study", "study_from_dict"]
