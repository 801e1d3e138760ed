"""Run a study into a folder: resume, truth warm-up, execution, progress, the results table.

    study = load_study("scenarios/studies/smoke.yaml")
    outcome = run_study(study, "out/smoke", executor="local", workers=2)

1. DIR/study.yaml records the study; a folder holding another study's results is refused.
2. Runs with a record in DIR/results.d are finished and skipped (resume). Records of runs the
   study no longer has stay on disk but are not in the table, so a study can grow (more
   seeds, another σ) into the same folder and only the new runs run.
3. The first remaining run runs in this process before any worker starts, so numba kernels
   changed since the last start compile once, not once per worker at the same time.
4. Warm-up: each distinct truth the remaining runs need (same source settings, dt, frames
   and seed) is simulated once, in parallel on the executor, into the truth cache; the runs
   then only perturb, track and score.
5. Runs go to the executor in chunks; each finished run's record is written atomically as it
   comes back, so Ctrl-C (or a crash) loses only the runs in flight. A failed run's
   traceback goes to DIR/errors.d/<run_id>.txt and the run is retried on the next start.
6. DIR/results.parquet is rebuilt from every record of the study (sim.study.table).
"""
from __future__ import annotations

import fnmatch
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import yaml
from tqdm import tqdm

from sim.base.errors import UserError
from sim.io.files import safe_load
from sim.io.outdir import STUDY, STUDY_REPORT, claim_folder, start_files
from sim.study.executors import EXECUTORS, Context, chunk_size, chunks, execute_run, make_executor

# release_lock_in_child: re-exported (its home was here)
from sim.study.lock import LOCK_FILE, lock, release_lock_in_child, unlock  # noqa: F401
from sim.study.spec import truth_identity
from sim.study.table import (
    ERRORS_DIR,
    TABLE_FILE,
    build_table,
    read_records,
    write_atomic,
    write_record,
    write_table,
)


@dataclass(frozen=True)
class StudyOutcome:
    out_dir: Path
    table: Path
    total: int          # runs in the study
    skipped: int        # finished before this start (resumed)
    ran: int            # finished in this start
    failed: int         # failed in this start (see errors.d/)
    workers: int
    wall_s: float       # this start, executor start-up and warm-up included  [s]
    warm_s: float       # truth warm-up  [s]
    run_s: float        # the runs themselves, after the warm-up  [s]

    @property
    def rate(self) -> float:
        """Runs per second while running (executor start-up and warm-up excluded)."""
        return self.ran / self.run_s if self.run_s > 0 else 0.0

    def line(self) -> str:
        if not self.ran and not self.failed:
            return f"nothing to run: all {self.total} runs were already done; table: {self.table}"
        fail = f", {self.failed} FAILED (see {self.out_dir / ERRORS_DIR})" if self.failed else ""
        return (
            f"{self.ran} runs in {self.wall_s:.1f} s ({self.rate:.2f} runs/s on {self.workers} "
            f"workers, truth warm-up {self.warm_s:.1f} s), {self.skipped} already done"
            f"{fail}; table: {self.table}"
        )


def run_study(study, out_dir, *, executor: str = "local", workers: int | None = None,
              address: str | None = None, keep_runs: bool = False,
              progress: bool = True) -> StudyOutcome:
    t0 = time.perf_counter()
    if executor not in EXECUTORS:
        raise UserError(f"unknown executor {executor!r}; known: {', '.join(EXECUTORS)}")
    if address and executor != "ray":
        raise UserError("--address needs --executor ray")
    out_dir = Path(out_dir)
    try:
        _claim_folder(study, out_dir)
        return _run_claimed(study, out_dir, executor, workers, address, keep_runs, progress, t0)
    finally:
        unlock()


def _run_claimed(study, out_dir: Path, executor, workers, address, keep_runs, progress,
                 t0) -> StudyOutcome:
    bad: dict[str, str] = {}
    done = read_records(out_dir, bad)
    _say_invalid(study, out_dir, bad)
    todo = [r for r in study.runs if r.run_id not in done]
    skipped = len(study.runs) - len(todo)
    ran = failed = 0
    warm_s = run_s = 0.0
    n_workers = workers or 0
    if todo:
        ctx = Context(scenario_files=study.scenario_files,
                      keep_runs_dir=str((out_dir / "runs").resolve()) if keep_runs else None,
                      env=_forwarded_env(executor, address))
        ex = None
        try:
            t1 = time.perf_counter()
            rest = _prime(todo, ctx, out_dir)
            ran = len(todo) - len(rest)
            run_s = time.perf_counter() - t1
            if rest:
                ex = make_executor(executor, ctx, workers, address)
                n_workers = ex.workers
                warm_s = _warm(study, rest, ex, progress)
                t1 = time.perf_counter()
                n_ok, failed = _execute(study, rest, ex, out_dir, len(study.runs) - len(rest),
                                        progress)
                ran += n_ok
                run_s += time.perf_counter() - t1
        except KeyboardInterrupt:
            if ex is not None:
                ex.close(interrupted=True)
                ex = None
            n = len(read_records(out_dir))
            print(f"\ninterrupted: {n} of {len(study.runs)} runs are saved in "
                  f"{out_dir / 'results.d'}; run the same command again to resume",
                  file=sys.stderr)
            raise
        finally:
            if ex is not None:
                ex.close()
    table_path = out_dir / TABLE_FILE
    write_table(build_table(study, read_records(out_dir)), table_path)
    return StudyOutcome(out_dir, table_path, len(study.runs), skipped, ran, failed, n_workers,
                        time.perf_counter() - t0, warm_s, run_s)


def _say_invalid(study, out_dir: Path, bad: dict[str, str]) -> None:
    """One line per invalid record of this study's runs: it is run again, never mixed in."""
    ours = {r.run_id for r in study.runs}
    for rid, why in sorted(bad.items()):
        if rid in ours:
            print(f"{out_dir / 'results.d' / (rid + '.json')}: invalid record ({why}); "
                  "the run is done again", file=sys.stderr)


def _prime(todo: list, ctx: Context, out_dir: Path) -> list:
    """Run the first run here, before any worker starts: numba kernels changed since the last
    start are compiled once (forked workers inherit them, others read numba's disk cache)
    instead of once per worker at the same time. A failure is left to the executor to
    report."""
    try:
        write_record(out_dir, execute_run(todo[0], ctx))
    except Exception:
        return todo
    return todo[1:]


def _claim_folder(study, out_dir: Path) -> None:
    """A study folder is one with the .robmot-study marker (sim.io.outdir.claim_folder), or
    a new or empty one; holding a study.yaml does not make a folder a study's."""
    marker = out_dir / "study.yaml"
    fresh = not out_dir.is_dir() or not any(out_dir.iterdir())
    claim_folder(out_dir, STUDY, "--out", legacy=_earlier_study_folder)
    if fresh:
        start_files(out_dir, STUDY_REPORT)
    lock(out_dir)
    for sub in ("results.d", ERRORS_DIR, "runs"):
        if (out_dir / sub).exists() and not (out_dir / sub).is_dir():
            raise UserError(f"{out_dir / sub}: expected a folder of the study (a file is "
                            "there); move it away")
    if marker.is_file():
        try:
            old = (safe_load(marker.read_text(encoding="utf-8")) or {}).get("name")
        except (OSError, UnicodeDecodeError, yaml.YAMLError, AttributeError):
            old = None        # a corrupt study.yaml: refused below as another study's
        if old != study.name:
            raise UserError(f"{out_dir}: holds the results of study {old!r}, not "
                            f"{study.name!r}; choose another --out")
    write_atomic(marker, study.text)


_STUDY_NAMES = ("study.yaml", "results.d", "errors.d", "runs", "results.parquet", "report.md",
                LOCK_FILE, ".robmot-study-report")


def _earlier_study_folder(out_dir: Path) -> bool:
    """A study folder written before the .robmot-study marker: its study.yaml and at least
    one result (results.d/*.json or results.parquet), and nothing but a study's own names
    (results.d/ holding records only); study.yaml beside other files is not enough."""
    names = {p.name: p for p in out_dir.iterdir()}
    if "study.yaml" not in names or not names["study.yaml"].is_file():
        return False
    if any(n not in _STUDY_NAMES and not fnmatch.fnmatchcase(n, "fig_*.png") for n in names):
        return False
    rec = names.get("results.d")
    records = rec is not None and rec.is_dir() and not rec.is_symlink() and any(
        p.suffix == ".json" for p in rec.iterdir())
    if rec is not None and records and any(p.suffix not in (".json", ".tmp")
                                           for p in rec.iterdir()):
        return False
    return records or ("results.parquet" in names and names["results.parquet"].is_file())


def _forwarded_env(executor: str, address: str | None) -> dict:
    """Workers on this machine share the driver's truth cache folder (a remote node's own
    default applies there: this machine's path means nothing on it)."""
    if executor == "ray" and address:
        return {}
    return {k: os.environ[k] for k in ("ROBMOT_CACHE",) if k in os.environ}


def _bar(progress: bool, **kw):
    return tqdm(file=sys.stderr, disable=not progress, dynamic_ncols=True, **kw)


def _warm(study, todo, ex, progress: bool) -> float:
    """Simulate each distinct truth the remaining runs need once (warm errors are left for
    the run itself to report)."""
    t0 = time.perf_counter()
    groups: dict[str, object] = {}
    for run in todo:
        groups.setdefault(truth_identity(study, run), run)
    reps = list(groups.values())
    with _bar(progress, total=len(reps), desc="truth", unit="seq", leave=False) as bar:
        for results in ex.imap("warm", chunks(reps, 1)):
            bar.update(len(results))
    return time.perf_counter() - t0


def _execute(study, todo, ex, out_dir: Path, n_done: int, progress: bool) -> tuple[int, int]:
    ran = failed = 0
    work = chunks(todo, chunk_size(len(todo), ex.workers))
    with _bar(progress, total=len(study.runs), initial=n_done, desc=study.name,
              unit="run") as bar:
        for results in ex.imap("run", work):
            for status, rid, payload in results:
                err = out_dir / ERRORS_DIR / f"{rid}.txt"
                if status == "ok":
                    write_record(out_dir, payload)
                    err.unlink(missing_ok=True)
                    ran += 1
                else:
                    write_atomic(err, str(payload))
                    failed += 1
                    bar.set_postfix(failed=failed)
            bar.update(len(results))
    return ran, failed
