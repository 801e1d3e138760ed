"""The search of `robmot tune`: Optuna's TPE over a Space, trials in batches, stored so that
a search resumes.

    spec = SearchSpec(space, start, "HOTA", budget=200, seed=0, settings={...})
    outcome = run_search(spec, lambda: make_pool("local", task, 2), db_path("casa.yaml"))

Trial 0 is the start configuration (preset + --set), so the best configuration found is never
worse than the start on the tuning data. Then TPE (multivariate, constant liar), its first ten
trials random.

Determinism. Trials are asked in batches of one per worker and told in the batch's order
once the whole batch is scored, and the sampler is made afresh for every batch with the seed
SeedSequence([seed, completed trials]): a batch's trials depend only on the seed, the batch
size and the trials completed before it, never on which worker finished first. So the same
seed and worker count give the same trials.

Resume. The study lives in Optuna's journal file storage beside the preset file
(``casa.yaml`` -> ``casa.optuna.journal``; an append-only log, cheap to open, where an SQLite
file costs SQLAlchemy's second of start-up). Ctrl-C marks the batch in flight FAIL (TPE ignores
failed trials; a batch killed harder is marked so on the next start) and the next start asks
that batch again, with the same sampler seed and history: a resumed search asks the trials an
uninterrupted one would have. Every write to the journal runs with Ctrl-C and SIGTERM held
until it is done (`sim.base.pool.held_signals`): an interrupt inside Optuna's journal lock would
leave the
lock file behind (every later write waits out its 30 s grace period) and, in Optuna 5.0's
`JournalFileOpenLock.release`, turn the KeyboardInterrupt into a FileNotFoundError. The
study's user attributes hold the search's settings (space,
objective, seed, start, data): a start with other settings is refused, one with a larger
budget continues.

Units. Trial records and values are in percent (the objective is a rate) in memory and in every
study made now, whose ``units`` user attribute says so. A study without it was made before the
objective was stored in percent: its trials are read back in percent, and the trials a resume
adds are stored as fractions, as its others are (TPE ranks the values, so the sampler sees what
an uninterrupted search would have).
"""
from __future__ import annotations

import datetime
import json
import math
import os
import shlex
import time
import warnings
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.base.errors import UserError
from sim.base.pool import held_signals
from sim.io.files import named_os_error
from sim.metrics.units import UNITS, is_rate, to_percent
from sim.tune.space import Space

STUDY_NAME = "robmot-tune"
N_STARTUP = 10            # random trials before TPE models the results
_WORST = -1e9             # what a non-finite objective counts as


@dataclass(frozen=True)
class SearchSpec:
    space: Space
    start: dict           # field values of the start configuration
    objective: str
    budget: int           # completed trials wanted in all (a resumed search counts old ones)
    seed: int
    settings: dict        # what else identifies the search (preset, fixed, data): JSON-able

    def identity(self) -> dict:
        return {"objective": self.objective, "seed": self.seed, "space": self.space.to_dict(),
                "start": self.start, **self.settings}


@dataclass(frozen=True)
class Trial:
    number: int           # Optuna's trial number (failed, interrupted trials take numbers too)
    values: dict          # TrackerConfig field values
    record: dict          # the objective's record: value, HOTA, ..., latency, fp, seconds
    start: bool = False   # the start configuration
    completed: str = ""   # when it completed (ISO date and time, from the storage)

    @property
    def value(self) -> float:
        return self.record["value"]


@dataclass(frozen=True)
class SearchOutcome:
    trials: tuple         # completed Trials, by number
    best: Trial
    start: Trial | None
    ran: int              # trials completed in this start
    resumed: int          # trials completed before it
    workers: int
    wall_s: float         # this start  [s]

    @property
    def trial_s(self) -> float:
        """Median worker seconds per trial (this start's and the resumed ones)."""
        return float(np.median([t.record["seconds"] for t in self.trials]))


def db_path(out) -> Path:
    """Where the study of preset file `out` is stored: FILE.yaml -> FILE.optuna.journal."""
    out = Path(out)
    stem = out.name[:-len(out.suffix)] if out.suffix else out.name
    return out.with_name(stem + ".optuna.journal")


def run_search(spec: SearchSpec, make_pool: Callable, db, progress=None) -> SearchOutcome:
    """Run (or resume) the search until `spec.budget` trials are complete.

    make_pool() -> a pool with .workers, .evaluate(list of values) and .close(interrupted);
    called only when trials remain. progress(trial, best, done, budget) after each trial."""
    # optional: optuna (the testbed extra)
    import optuna
    from optuna.trial import TrialState

    if spec.budget < 1:
        raise UserError(f"--budget {spec.budget}: expected at least 1 trial")
    t0 = time.perf_counter()
    db = Path(db)
    db.parent.mkdir(parents=True, exist_ok=True)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    with _Lock(db), warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        with _journal(db):
            study = _open(db, spec)
            for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
                study.tell(t.number, state=TrialState.FAIL)     # a batch killed in flight
            done = _complete(study)
            resumed = len(done)
            if not done and not study.get_trials(deepcopy=False, states=(TrialState.WAITING,)):
                study.enqueue_trial(spec.space.params_of(spec.start), user_attrs={"start": True})
        workers = 0
        if len(done) < spec.budget:
            pool = make_pool()
            workers = pool.workers
            interrupted = True
            try:
                _batches(study, spec, pool, done, progress, db)
                interrupted = False
            finally:
                pool.close(interrupted=interrupted)
        done = _complete(study)
    best = max(done, key=lambda t: (t.value, -t.number))
    start = next((t for t in done if t.start), None)
    return SearchOutcome(tuple(done), best, start, len(done) - resumed, resumed, workers,
                         time.perf_counter() - t0)


def _batches(study, spec: SearchSpec, pool, done: list, progress, db) -> None:
    from optuna.trial import TrialState  # optional: optuna (the testbed extra)

    dists = spec.space.distributions()
    in_fractions = _in_fractions(study)         # see Units in the module docstring
    best = max(done, key=lambda t: (t.value, -t.number)) if done else None
    while len(done) < spec.budget:
        k = min(pool.workers, spec.budget - len(done))
        study.sampler = _sampler(spec.seed, len(done))
        asked = []
        try:
            for _ in range(k):
                with _journal(db):
                    asked.append(study.ask(dists))
            # the start trial scores the start values themselves (not rounded)
            values = [{f: spec.start[f] for f in spec.space.fields} if t.user_attrs.get("start")
                      else spec.space.values(t.params) for t in asked]
            records = pool.evaluate(values)
        except BaseException:
            for t in asked:        # asked again on the next start (see the module docstring)
                try:
                    with _journal(db):
                        study.tell(t, state=TrialState.FAIL)
                except Exception:  # noqa: BLE001 - marked on the next start instead
                    pass
            raise
        for t, v, r in zip(asked, values, records, strict=False):
            value = r["value"]
            r = {**r, "value": float(value) if value is not None and math.isfinite(value)
                 else _WORST}
            stored = _scaled(r, in_fractions, lambda v: v / 100.0)   # as the study stores it
            with _journal(db):
                t.set_user_attr("values", v)
                t.set_user_attr("record", stored)
                study.tell(t, stored["value"])
            trial = Trial(t.number, v, r, bool(t.user_attrs.get("start", False)),
                          datetime.datetime.now().isoformat(timespec="seconds"))
            done.append(trial)
            if best is None or trial.value > best.value:
                best = trial
            if progress is not None:
                progress(trial, best, len(done), spec.budget)


def _sampler(seed: int, n_done: int):
    import optuna  # optional: optuna (the testbed extra)

    s = int(np.random.SeedSequence([seed, n_done]).generate_state(1)[0])
    return optuna.samplers.TPESampler(seed=s, multivariate=True, constant_liar=True,
                                      n_startup_trials=N_STARTUP)


def check_journal(db) -> None:
    """A search's journal (FILE.optuna.journal) checked line by line before Optuna reads or
    appends to it: every line a complete JSON record (an object with an op_code) ending in a
    newline. A line cut short (tune on a full disk, a killed copy) or damaged is one UserError
    naming the journal and the line, and how to drop it: `truncate -s OFFSET FILE` keeps
    every record before it (the trials completed until then; a trial the dropped lines had
    not finished is asked again), then the same command resumes."""
    db = Path(db)
    try:
        data = db.read_bytes()
    except FileNotFoundError:
        return
    except OSError as exc:
        raise UserError(f"{db}: cannot read the search's journal: {exc.strerror or exc}") from None
    offset = 0
    for lineno, line in enumerate(data.splitlines(keepends=True), 1):
        problem = None
        if not line.endswith(b"\n"):
            problem = "ends mid-record (a write cut short, e.g. on a full disk)"
        else:
            try:
                rec = json.loads(line)
            except ValueError:          # JSONDecodeError, UnicodeDecodeError
                rec = None
            if not (isinstance(rec, dict) and isinstance(rec.get("op_code"), int)):
                problem = "is not a complete journal record"
        if problem:
            raise UserError(f"{db}:{lineno}: the search's journal {problem}; to drop line "
                            f"{lineno} and what follows and resume from the trials before it, "
                            f"run `truncate -s {offset} {shlex.quote(str(db))}`, then the same "
                            "command")
        offset += len(line)


def _storage(db):
    """Optuna's journal storage of a search, its file checked first (check_journal)."""
    # optional: optuna (the testbed extra)
    import optuna
    from optuna.storages.journal import JournalFileBackend

    check_journal(db)
    try:
        return optuna.storages.JournalStorage(JournalFileBackend(str(db)))
    except _REPLAY_ERRORS as exc:
        raise _not_replayed(db, exc) from None


# what Optuna's replay of well-formed journal lines raises on records it rejects
_REPLAY_ERRORS = (AssertionError, TypeError, KeyError, ValueError, IndexError)


def _not_replayed(db, exc) -> UserError:
    return UserError(f"{db}: the search's journal does not replay ({type(exc).__name__}: "
                     f"{str(exc)[:80] or 'a bad record'}); delete it to start afresh, or choose "
                     "another --out")


def _load(db, storage):
    """optuna.load_study of a checked journal whose records still do not replay (well-formed
    lines Optuna's replay rejects): one UserError naming the journal."""
    import optuna  # optional: optuna (the testbed extra)

    try:
        return optuna.load_study(study_name=STUDY_NAME, storage=storage)
    except _REPLAY_ERRORS as exc:
        raise _not_replayed(db, exc) from None


def _open(db: Path, spec: SearchSpec):
    import optuna  # optional: optuna (the testbed extra)

    storage = _storage(db)
    ident = json.loads(json.dumps(spec.identity(), sort_keys=True, default=str))
    try:
        names = optuna.study.get_all_study_names(storage)
    except _REPLAY_ERRORS as exc:
        raise _not_replayed(db, exc) from None
    if STUDY_NAME in names:
        study = _load(db, storage)
        old = study.user_attrs.get("settings")
        if old != ident:
            diff = sorted(k for k in set(old or {}) | set(ident)
                          if (old or {}).get(k) != ident.get(k))
            raise UserError(f"{db}: holds a search with other settings ({', '.join(diff)} "
                            "differ); delete it to start afresh, or choose another --out")
        return study
    study = optuna.create_study(storage=storage, study_name=STUDY_NAME, direction="maximize")
    study.set_user_attr("settings", ident)
    study.set_user_attr("units", dict(UNITS))
    return study


def _in_fractions(study) -> Callable[[str], bool]:
    """Which record keys the study stores as fractions: none for a study made now (``units``);
    for one made before, the rates and the value (when the objective is a rate). Read once a
    study, not once a record."""
    attrs = study.user_attrs
    if attrs.get("units") == UNITS:
        return lambda k: False
    value_too = is_rate((attrs.get("settings") or {}).get("objective"))
    return lambda k: is_rate(k) or (k == "value" and value_too)


def _scaled(record: dict, in_fractions: Callable[[str], bool], f) -> dict:
    return {k: f(v) if in_fractions(k) and isinstance(v, float) and v != _WORST else v
            for k, v in record.items()}


def read_trials(db) -> list[Trial]:
    """The completed trials stored in a search's journal (for reports)."""
    import optuna  # optional: optuna (the testbed extra)

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return _complete(_load(db, _storage(db)))


def search_seconds(db) -> float:
    """How long a stored search has run, over all its starts: the length of the union of its
    trials' [start, complete] intervals (pauses between starts do not count)."""
    import optuna  # optional: optuna (the testbed extra)

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    spans = sorted((t.datetime_start.timestamp(), t.datetime_complete.timestamp())
                   for t in _load(db, _storage(db)).trials
                   if t.datetime_start is not None and t.datetime_complete is not None)
    total, end = 0.0, -math.inf
    for a, b in spans:
        if b > end:
            total += b - max(a, end)
            end = b
    return total


def _complete(study) -> list[Trial]:
    from optuna.trial import TrialState  # optional: optuna (the testbed extra)

    out = []
    in_fractions = _in_fractions(study)
    for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        done = t.datetime_complete.isoformat(timespec="seconds") if t.datetime_complete else ""
        out.append(Trial(t.number, dict(t.user_attrs["values"]),
                         _scaled(dict(t.user_attrs["record"]), in_fractions, to_percent),
                         bool(t.user_attrs.get("start", False)), done))
    return sorted(out, key=lambda t: t.number)


@contextmanager
def _journal(db):
    """A write to the journal: Ctrl-C and SIGTERM held until it is done (held_signals), and
    an OSError without a file name (a write() on a full disk) naming the journal."""
    with held_signals():
        try:
            yield
        except OSError as exc:
            raise named_os_error(exc, db) from None


class _Lock:
    """FILE.optuna.search-lock, held while a search runs: two searches never share a study
    (Optuna's own FILE.optuna.journal.lock only guards each write)."""

    def __init__(self, db: Path):
        self.path = db.with_suffix(".search-lock")

    def __enter__(self):
        import fcntl  # here: POSIX only, for the lock of a shared search

        self.fd = os.open(self.path, os.O_CREAT | os.O_RDWR, 0o644)
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(self.fd)
            raise UserError(
                f"{self.path.with_suffix('.journal')}: another robmot tune is searching "
                "this study; wait for it or choose another --out"
            ) from None
        return self

    def __exit__(self, *exc):
        self.path.unlink(missing_ok=True)
        os.close(self.fd)
