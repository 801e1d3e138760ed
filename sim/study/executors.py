"""Where a study's runs execute: a local process pool, or Ray tasks (local instance or cluster).

Both executors run the same worker functions on the same chunks of runs and stream back one
result list per chunk as it finishes, in completion order; the driver (sim.study.driver)
writes the records and orders the table, so the executor never changes the results.

A worker gets a `Context` once (the scenario files' parsed mappings, where to keep run
folders, environment variables such as ROBMOT_CACHE) and then chunks of `Run`s. It builds
each run's scenario from the mapping, so Ray workers on other machines need the package but
not the study's files. On a remote cluster the truth cache is per node: the driver's warm-up
fills its own machine's cache, the other nodes simulate each truth once on first use.
"""
from __future__ import annotations

import itertools
import os
import time
import traceback
from collections.abc import Callable, Iterator
from concurrent.futures import as_completed
from dataclasses import dataclass, field
from pathlib import Path

from sim.base.errors import UserError

# held_signals: re-exported (sim.tune and the tests import it from here)
from sim.base.pool import held_signals, kill_workers, process_pool  # noqa: F401
from sim.run.runner import load_scenario_truth, run_scenario
from sim.study.lock import release_lock_in_child
from sim.study.spec import build_scenario
from sim.study.table import flatten_metrics

EXECUTORS = ("local", "ray")


@dataclass(frozen=True, eq=False)
class Context:
    scenario_files: dict            # Study.scenario_files: entry -> ScenarioFile
    keep_runs_dir: str | None = None   # write run folders under this folder (--keep-runs)
    env: dict = field(default_factory=dict)   # set in each worker before it runs anything


# --------------------------------------------------------------------------------------------
# worker side
# --------------------------------------------------------------------------------------------
def execute_run(run, ctx: Context) -> dict:
    """Run one study run; its record (sim.study.table) without touching the study folder."""
    scenario = build_scenario(ctx.scenario_files[run.scenario_key], run)
    out_dir = Path(ctx.keep_runs_dir) / run.run_id if ctx.keep_runs_dir else None
    t0 = time.perf_counter()
    result = run_scenario(scenario, out_dir=out_dir, tracker=run.tracker)
    wall = time.perf_counter() - t0
    rec = {"run_id": run.run_id, "study": run.study, "scenario": run.scenario,
           "tracker": run.tracker, "seed": run.seed, "params": dict(run.params),
           "metrics": flatten_metrics(result.metrics), "wall_s": wall,
           "timings": dict(result.timings), "truth_cache_hit": bool(result.truth_cache_hit)}
    if result.metrics.get("unavailable"):   # metrics the tracker gave no fields for: why
        rec["unavailable"] = dict(result.metrics["unavailable"])
    return rec


def warm_truth(run, ctx: Context) -> dict:
    """Simulate (or find in the cache) the truth a run needs."""
    t0 = time.perf_counter()
    truth = load_scenario_truth(build_scenario(ctx.scenario_files[run.scenario_key], run))
    return {"run_id": run.run_id, "cache_hit": truth.cache_hit,
            "wall_s": time.perf_counter() - t0}


WORKER_FUNCTIONS: dict[str, Callable] = {"run": execute_run, "warm": warm_truth}


def run_chunk(kind: str, chunk: list, ctx: Context) -> list[tuple[str, str, object]]:
    """[(status, run_id, record or traceback text)]: one failing run does not lose the others."""
    os.environ.update(ctx.env)
    fn = WORKER_FUNCTIONS[kind]
    out = []
    for run in chunk:
        try:
            out.append(("ok", run.run_id, fn(run, ctx)))
        except Exception:   # reported per run by the driver (errors.d/), the study goes on
            out.append(("error", run.run_id, traceback.format_exc()))
    return out


_CTX: Context | None = None


# the signals the driver stops on (sim.cli: SIGTERM is raised as an interrupt too)


def _init_local_worker(ctx: Context) -> None:
    """After sim.base.pool's start of every worker (SIGINT ignored, SIGTERM default, dies with the
    driver)."""
    global _CTX
    _CTX = ctx
    os.environ.update(ctx.env)
    release_lock_in_child()


def _local_call(kind: str, chunk: list):
    return run_chunk(kind, chunk, _CTX)


# --------------------------------------------------------------------------------------------
# driver side
# --------------------------------------------------------------------------------------------
def chunk_size(n_runs: int, workers: int) -> int:
    """Chunks amortise per-task overhead but coarsen progress and resume: aim at >= 8 chunks
    per worker, at most 8 runs each."""
    return max(1, min(8, n_runs // max(1, workers * 8)))


def chunks(items: list, size: int) -> list[list]:
    return [items[i:i + size] for i in range(0, len(items), size)]


def default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:   # not Linux
        return os.cpu_count() or 1


def init_ray(workers: int | None, address: str | None) -> bool:
    """Start Ray unless it runs already; True when this call started it (the caller then
    shuts it down). No address: a fresh local instance with `workers` CPUs (default: this
    machine's), even if RAY_ADDRESS or `ray start` exists; an address: join that cluster."""
    import ray  # optional dependency (the `ray` extra), imported only when used

    if ray.is_initialized():
        return False
    kw = dict(include_dashboard=False, log_to_driver=False, logging_level="ERROR",
              configure_logging=True)
    if address:
        ray.init(address=address, **kw)
    else:
        ray.init(address="local", num_cpus=workers or default_workers(), **kw)
    return True


class LocalExecutor:
    """concurrent.futures.ProcessPoolExecutor over `workers` processes (fork on Linux: the
    workers inherit the imported modules and compiled kernels)."""

    name = "local"

    def __init__(self, ctx: Context, workers: int):
        self.workers = workers
        with held_signals():
            self._pool = process_pool(workers, _init_local_worker, (ctx,))

    def imap(self, kind: str, work: list[list]) -> Iterator[list]:
        with held_signals():         # submit forks the workers
            futures = {self._pool.submit(_local_call, kind, c): c for c in work}
        for fut in as_completed(futures):
            try:
                yield fut.result()
            except Exception:   # the worker process died (killed, out of memory)
                tb = traceback.format_exc()
                yield [("error", r.run_id, tb) for r in futures[fut]]

    def close(self, interrupted: bool = False) -> None:
        if interrupted:
            # stop now: drop queued chunks and end the workers busy with one (their runs
            # have no record yet, so a rerun does them again; a killed run's temp folder is
            # swept on the next start)
            kill_workers(self._pool)
        self._pool.shutdown(wait=True)


class RayExecutor:
    """The same chunks as Ray tasks. No address: a local Ray instance with `workers` CPUs;
    an address ('auto', 'ray://host:10001', 'host:6379'): join that cluster.

    A chunk whose worker process or node dies (a node killed, `ray stop` on it, out of
    memory) is resubmitted by Ray, up to NODE_LOSS_RETRIES times, on the nodes that remain,
    so the study goes on; a run that fails in Python is reported by run_chunk and never
    retried. At most IN_FLIGHT_PER_CPU chunks per CPU of the cluster are submitted at a time:
    a node that dies loses little queued work, and the driver's wait stays cheap on a
    10,000-run study."""

    name = "ray"
    NODE_LOSS_RETRIES = 3
    IN_FLIGHT_PER_CPU = 4

    def __init__(self, ctx: Context, workers: int | None, address: str | None = None):
        import ray  # optional dependency (the `ray` extra), imported only when used

        self._ray = ray
        self._owns = init_ray(workers, address)
        self.workers = int(ray.cluster_resources().get("CPU", workers or 1))
        self._ctx_ref = ray.put(ctx)
        self._task = ray.remote(num_cpus=1, max_retries=self.NODE_LOSS_RETRIES)(run_chunk)
        self._pending: dict = {}

    def imap(self, kind: str, work: list[list]) -> Iterator[list]:
        ray = self._ray
        queue = iter(work)
        window = max(2, self.IN_FLIGHT_PER_CPU * self.workers)
        self._pending = {}

        def submit(n: int) -> None:
            for c in itertools.islice(queue, n):
                self._pending[self._task.remote(kind, c, self._ctx_ref)] = c

        submit(window)
        while self._pending:
            ready, _ = ray.wait(list(self._pending), num_returns=1)
            for ref in ready:
                chunk = self._pending.pop(ref)
                submit(1)
                try:
                    yield ray.get(ref)
                except Exception:   # the task or its worker failed outside run_chunk
                    tb = traceback.format_exc()
                    yield [("error", r.run_id, tb) for r in chunk]

    def close(self, interrupted: bool = False) -> None:
        ray = self._ray
        if interrupted:
            for ref in list(self._pending):
                try:
                    ray.cancel(ref, force=True)
                except Exception:   # already finished or gone: nothing to stop
                    pass
        self._pending = {}
        if self._owns:
            ray.shutdown()


def make_executor(name: str, ctx: Context, workers: int | None = None, address: str | None = None):
    if name == "local":
        if address:
            raise UserError("--address needs --executor ray")
        return LocalExecutor(ctx, workers or default_workers())
    if name == "ray":
        try:
            import ray  # noqa: F401  (optional dependency: is it installed?)
        except ImportError:
            raise UserError("--executor ray: the ray package is not installed") from None
        return RayExecutor(ctx, workers, address)
    raise UserError(f"unknown executor {name!r}; known: {', '.join(EXECUTORS)}")
