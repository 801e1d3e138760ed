"""Where the trials of `robmot tune` run: here, a local process pool, or Ray actors.

Each pool builds one objective per worker from the task (``task.make``: parsed detections and
one KittiEvaluation, or the study's runs) and keeps it; ``evaluate(values_list)`` scores a
batch of configurations and returns their records in the batch's order, so the search never
depends on which worker finished first.

Local workers are forked (they inherit the imported modules and compiled kernels) and ignore
SIGINT: Ctrl-C reaches the driver, which stops them. Their temporary files live under one
scratch folder the pool removes on close. Ray actors get the task through the object store,
so the nodes of a cluster need the package but none of the data files.
"""
from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from sim.base.errors import UserError
from sim.base.pool import kill_workers, process_pool
from sim.study.executors import default_workers, init_ray

EXECUTORS = ("local", "ray")


class InProcess:
    """One worker: this process (tests, --workers 1)."""

    name = "local"

    def __init__(self, task):
        self._scratch = Path(tempfile.mkdtemp(prefix="robmot-tune-"))
        self._objective = task.make(self._scratch)
        self.workers = 1

    def evaluate(self, values_list: list[dict]) -> list[dict]:
        return [self._objective(v) for v in values_list]

    def close(self, interrupted: bool = False) -> None:
        self._objective.close()
        shutil.rmtree(self._scratch, ignore_errors=True)


_OBJECTIVE = None


def _init_local(task, scratch: str) -> None:
    global _OBJECTIVE                  # after sim.base.pool's start of every worker
    own = Path(tempfile.mkdtemp(prefix=f"w{os.getpid()}-", dir=scratch))
    tempfile.tempdir = str(own)        # KittiEvaluation's own temporary folders go here too
    _OBJECTIVE = task.make(own)


def _local_call(values: dict) -> dict:
    return _OBJECTIVE(values)


class LocalPool:
    """`workers` forked processes (concurrent.futures), one objective each."""

    name = "local"

    def __init__(self, task, workers: int):
        self.workers = workers
        self._scratch = Path(tempfile.mkdtemp(prefix="robmot-tune-"))
        self._pool = process_pool(workers, _init_local, (task, str(self._scratch)))

    def evaluate(self, values_list: list[dict]) -> list[dict]:
        futures = [self._pool.submit(_local_call, v) for v in values_list]
        return [f.result() for f in futures]

    def close(self, interrupted: bool = False) -> None:
        if interrupted:
            kill_workers(self._pool)      # a trial in flight is asked again on the next start
        self._pool.shutdown(wait=True)
        shutil.rmtree(self._scratch, ignore_errors=True)


class _Actor:
    def __init__(self, task):
        self._objective = task.make(None)

    def evaluate(self, values: dict) -> dict:
        return self._objective(values)

    def close(self) -> None:
        self._objective.close()


class RayPool:
    """One Ray actor per CPU. No address: a local Ray instance with `workers` CPUs; an
    address ('auto', 'ray://host:10001', 'host:6379'): that cluster, one actor per CPU."""

    name = "ray"

    def __init__(self, task, workers: int | None, address: str | None = None):
        import ray  # optional: the ray extra

        self._ray = ray
        self._owns = init_ray(workers, address)
        cpus = int(ray.cluster_resources().get("CPU", 1))
        self.workers = min(workers, cpus) if (workers and address) else cpus
        task_ref = ray.put(task)
        actor = ray.remote(num_cpus=1, max_restarts=0)(_Actor)
        self._actors = [actor.remote(task_ref) for _ in range(self.workers)]

    def evaluate(self, values_list: list[dict]) -> list[dict]:
        refs = [self._actors[i % self.workers].evaluate.remote(v)
                for i, v in enumerate(values_list)]
        return self._ray.get(refs)

    def close(self, interrupted: bool = False) -> None:
        if not interrupted:
            try:   # their temporary folders; a killed actor leaves them to the OS
                self._ray.get([a.close.remote() for a in self._actors], timeout=30)
            except Exception:
                pass
        for a in self._actors:
            try:
                self._ray.kill(a)
            except Exception:   # already gone
                pass
        self._actors = []
        if self._owns:
            self._ray.shutdown()


def make_pool(executor: str, task, workers: int | None = None, address: str | None = None):
    if executor not in EXECUTORS:
        raise UserError(f"unknown executor {executor!r}; known: {', '.join(EXECUTORS)}")
    if address and executor != "ray":
        raise UserError("--address needs --executor ray")
    if executor == "ray":
        try:
            # optional: the ray extra
            import ray  # noqa: F401
        except ImportError:
            raise UserError("--executor ray: the ray package is not installed") from None
        return RayPool(task, workers, address)
    workers = workers or default_workers()
    return InProcess(task) if workers == 1 else LocalPool(task, workers)
