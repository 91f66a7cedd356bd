"""A sweep's tasks run on a process pool here or as Ray tasks on a cluster, through one interface.

`Sweep` takes picklable tasks (a module-level function and its arguments) and yields each result as it
finishes. Without ``ray_address`` it is the process pool the offline commands always used: one spawned
process per task (``max_tasks_per_child=1``: pybullet keeps a world's memory after disconnect), ``jobs``
at a time. With ``ray_address`` "local" it starts Ray on this machine with ``jobs`` CPUs (``ray.init``);
any other address joins that cluster (``ray.init(address=...)``), and each task is a Ray task of one CPU
in a worker that exits after it (``max_calls=1``, the pool's reason). The driver only moves the small
return values: the tasks read their inputs from and write their outputs to a path every node shares.

A killed worker's task runs again once: Ray's ``max_retries``; on the pool, a dead worker breaks the
pool, so the tasks it held are resubmitted once to a new pool. An exception the task itself raises is
not retried (running it again would raise it again) and reaches the caller.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Hashable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

RETRIES = 1  # reruns of a task whose worker died (a second death fails the sweep)
LOCAL = "local"  # --ray local: Ray on this machine


class ClusterError(ValueError):
    """Ray asked for but not usable (not installed, or no cluster at the address): a usage error (exit 2)."""


def import_ray():
    """The ``ray`` module; ClusterError naming the extra when it is not installed."""
    try:
        import ray
    except ImportError as e:
        raise ClusterError("--ray needs Ray: pip install 'offroad-pilot[cluster]'") from e
    return ray


class Sweep:
    """Run tasks on the pool (``ray_address`` None) or on Ray, ``jobs`` at a time (Ray on a cluster: as
    many as its CPUs take). Use as a context manager; `submit` then `completed`."""

    def __init__(self, jobs: int = 1, ray_address: str | None = None):
        if jobs < 1:
            raise ValueError(f"--jobs must be >= 1, got {jobs}")
        self.jobs = jobs
        self.ray_address = ray_address
        self._pool: ProcessPoolExecutor | None = None
        self._ray = None
        self._started_ray = False
        self._pending: dict[Any, tuple[Hashable, Callable, tuple, int]] = {}  # future/ref -> (key, fn, args, tries)
        self._remote_of: dict[Callable, Any] = {}

    # the two back ends ------------------------------------------------------------------------------
    def __enter__(self) -> Sweep:
        if self.ray_address is None:
            self._pool = self._new_pool()
            return self
        ray = self._ray = import_ray()
        if not ray.is_initialized():
            try:
                if self.ray_address == LOCAL:
                    ray.init(num_cpus=self.jobs, include_dashboard=False, log_to_driver=False)
                else:
                    ray.init(address=self.ray_address, log_to_driver=False)
            except ConnectionError as e:
                raise ClusterError(f"--ray {self.ray_address}: no Ray cluster there ({e})") from e
            except ValueError as e:  # Ray's own refusal of the address ("Invalid address format")
                raise ClusterError(f"--ray {self.ray_address}: {e}") from e
            self._started_ray = True
        return self

    def __exit__(self, *exc) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
        if self._started_ray:
            self._ray.shutdown()

    def _new_pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=self.jobs, max_tasks_per_child=1,
                                   mp_context=multiprocessing.get_context("spawn"))

    @property
    def slots(self) -> int:
        """How many tasks to keep in flight: ``jobs`` here, the cluster's CPUs on Ray."""
        if self._ray is not None and self.ray_address != LOCAL:
            return max(1, int(self._ray.cluster_resources().get("CPU", 1)))
        return self.jobs

    @property
    def in_flight(self) -> int:
        return len(self._pending)

    def submit(self, key: Hashable, fn: Callable, *args) -> None:
        """Start ``fn(*args)``; `completed` yields ``(key, result)`` when it is done."""
        self._start(key, fn, args, 0)

    def _start(self, key, fn, args, tries: int) -> None:
        if self._ray is None:
            handle = self._pool.submit(fn, *args)
        else:
            remote = self._remote_of.get(fn)
            if remote is None:
                remote = self._remote_of[fn] = self._ray.remote(num_cpus=1, max_calls=1, max_retries=RETRIES)(fn)
            handle = remote.remote(*args)
        self._pending[handle] = (key, fn, args, tries)

    def next_completed(self) -> tuple[Hashable, Any]:
        """Wait for one task in flight to finish: ``(key, result)``; a task whose worker died is rerun
        (once) before it counts."""
        while True:
            if not self._pending:
                raise LookupError("no task in flight")
            if self._ray is not None:
                ready, _ = self._ray.wait(list(self._pending), num_returns=1)
                key, *_ = self._pending.pop(ready[0])
                try:
                    return key, self._ray.get(ready[0])  # Ray reran it after a worker death (max_retries)
                except self._ray.exceptions.RayTaskError:  # the task's own exception (its class too), as on the pool
                    raise
                except self._ray.exceptions.RayError as exc:  # a worker or node lost beyond the retry
                    raise ClusterError(f"task {key}: {type(exc).__name__}: {exc}") from None
            done, _ = wait(list(self._pending), return_when=FIRST_COMPLETED)
            future = next(iter(done))
            if isinstance(future.exception(), BrokenProcessPool):
                self._restart_broken_pool()
                continue
            key, *_ = self._pending.pop(future)
            return key, future.result()  # a task's own exception is raised here

    def _restart_broken_pool(self) -> None:
        """A dead worker broke the pool (every task it held fails): a new pool, and each task that failed
        so submitted again, unless it has had its retry; the tasks that finished before stay done."""
        wait(list(self._pending))  # the broken pool fails all that it held
        self._pool.shutdown(wait=True)
        self._pool = self._new_pool()
        for future, (key, fn, args, tries) in list(self._pending.items()):
            if isinstance(future.exception(), BrokenProcessPool):
                if tries >= RETRIES:
                    raise ClusterError(f"task {key}: its worker died {tries + 1} times (the process pool broke "
                                       f"each time); nothing more is retried") from future.exception()
                del self._pending[future]
                self._start(key, fn, args, tries + 1)

    def completed(self) -> Iterator[tuple[Hashable, Any]]:
        """``(key, result)`` of every task in flight, as each finishes."""
        while self._pending:
            yield self.next_completed()
