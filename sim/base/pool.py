"""Worker processes that never outlive their driver: the one helper every process pool of the
testbed starts its workers through (study, tune, reproduce, regress, sim-to-real,
tune-online).

A worker asks Linux to SIGTERM it when its driver dies, however the driver dies (SIGKILL
too, PR_SET_PDEATHSIG), and exits at once when the driver died before that took effect, so no
worker lives on holding the caller's pipes or writing into a dead driver's temporary folder.
"""
from __future__ import annotations

import os
import signal
import threading
from typing import TYPE_CHECKING, Any, Literal

if TYPE_CHECKING:     # annotations only: multiprocessing is imported when a pool starts
    from collections.abc import Callable
    from concurrent.futures import ProcessPoolExecutor
    from types import FrameType, TracebackType


def die_with_parent(driver_pid: int | None = None) -> None:
    """Linux: SIGTERM this worker when the driver dies, however it dies (SIGKILL too), so no
    worker lives on holding the caller's pipes. With `driver_pid`, also exit at once when the
    driver died before this took effect."""
    try:
        import ctypes  # here: only in a worker, for Linux's prctl

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)     # PR_SET_PDEATHSIG
    except (OSError, AttributeError):                    # not Linux: the driver's close()
        return
    if driver_pid is not None and os.getppid() != driver_pid:   # died before prctl took effect
        os._exit(1)


def kill_workers(pool: ProcessPoolExecutor) -> None:
    """Cancel a ProcessPoolExecutor's queued work and SIGKILL its workers (the caller then
    shuts it down). SIGKILL, not SIGTERM: a worker forked a moment ago may not have replaced
    the signal handlers it inherited yet and would survive a SIGTERM, and the shutdown would
    then wait for it forever. (ProcessPoolExecutor has no public terminate: its process table
    is private.)"""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        p.kill()


def _start_worker(driver_pid: int, initializer: Callable[..., object] | None,
                  initargs: tuple[Any, ...]) -> None:
    """Every pool worker's first step: Ctrl-C reaches the whole process group, so only the
    driver handles it (and ends us, worker_pool); SIGTERM ends a worker at once (the driver's
    own handler came with the fork); die with the driver; then the pool's own initializer."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    die_with_parent(driver_pid)
    if initializer is not None:
        initializer(*initargs)


def process_pool(workers: int, initializer: Callable[..., object] | None = None,
                 initargs: tuple[Any, ...] = ()) -> ProcessPoolExecutor:
    """A ProcessPoolExecutor of `workers` forked processes (fork where the platform has it:
    they inherit the imported modules, registered trackers and compiled kernels) whose workers
    die with this process. The caller shuts it down; worker_pool does that for a block."""
    # start-up: loads multiprocessing, concurrent.futures
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    method = "fork" if "fork" in mp.get_all_start_methods() else None
    return ProcessPoolExecutor(max_workers=max(1, workers), mp_context=mp.get_context(method),
                               initializer=_start_worker,
                               initargs=(os.getpid(), initializer, initargs))


class worker_pool:
    """``with worker_pool(n) as pool:`` a process_pool for the block. Leaving the block by an
    exception (Ctrl-C, SIGTERM, an error) cancels the queued work and kills the workers
    instead of waiting for them; a SIGKILLed driver's workers die with it (die_with_parent)."""

    def __init__(self, workers: int, initializer: Callable[..., object] | None = None,
                 initargs: tuple[Any, ...] = ()) -> None:
        self._args = (workers, initializer, initargs)

    def __enter__(self) -> ProcessPoolExecutor:
        self.pool = process_pool(*self._args)
        return self.pool

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> Literal[False]:
        if exc_type is not None:
            kill_workers(self.pool)
        self.pool.shutdown(wait=True)
        return False


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class held_signals:
    """Hold SIGINT and SIGTERM while the block runs, then deliver the first that came to the
    handler it would have reached. Used where a stop must not land: while the pool forks (a
    Ctrl-C inside fork's at-fork handlers was raised there and swallowed, 'Exception ignored
    in _releaseLock', and the study then ran to its end with exit 0) and while `robmot tune`
    writes its Optuna journal (sim.tune.search). A stop signal only sets a flag (Python runs
    signal handlers in the main thread, whichever thread the signal reached; blocking it with
    a signal mask would miss other threads, pyarrow's among them) and is raised through the
    usual handler once the block ends, in the caller's own code. Forked workers start with
    this handler and replace it first thing (_init_local_worker). Outside the main thread,
    which never receives signals, it does nothing."""

    def __enter__(self) -> None:
        self._caught: list[int] = []
        self._old: dict[signal.Signals, Any] = {}
        if threading.current_thread() is threading.main_thread():
            self._old = {sig: signal.signal(sig, self._catch)
                         for sig in STOP_SIGNALS}

    def _catch(self, signum: int, frame: FrameType | None) -> None:
        self._caught.append(signum)

    def __exit__(self, *exc: object) -> Literal[False]:
        for sig, handler in self._old.items():
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)
        if self._caught:
            signal.raise_signal(self._caught[0])
        return False
