"""The onboard 100 Hz loop: CAN receive thread -> Controller.step -> transmitter, on a rate keeper.

Each cycle: drain the frames the receive thread queued, run the controller on the monotonic clock,
send its frames (a fresh counter every cycle, allow-listed ids only — never the kernel's cyclic send,
which would keep commanding if this process hung), tell the service notifier the loop is alive, record
the cycle's CPU time and period error, sleep to the next deadline. The loop ends on ``stop`` (set by a
signal handler) or after ``duration_s``.
"""

from __future__ import annotations

import functools
import sys
import threading
import time
from dataclasses import dataclass, field

from foundation.realtime.rate_keeper import RateKeeper
from vehicle.runtime import log_records

GIL_SWITCH_INTERVAL_S = 0.0002


def use_realtime_switch_interval() -> None:
    """The 100 Hz loop shares the interpreter with the receive, planner and log threads: hand the GIL
    over every 0.2 ms instead of CPython's 5 ms, so a thread that holds it when the loop wakes delays the
    cycle by at most ~0.2 ms — the loop's period error p99 follows the interval: ~1.0 / 0.6 / 0.25 ms at
    1 / 0.5 / 0.2 ms (bench/bench_control_loop.py under the unit's SCHED_RR, 2026-12-24), at the same CPU
    per cycle — and the feedback frames stay well inside their input timeouts (30 ms for the IMU); and keep
    BLAS to one thread (``limit_blas_threads``): the real-time process setup, in one call."""
    sys.setswitchinterval(GIL_SWITCH_INTERVAL_S)
    limit_blas_threads()


def limit_blas_threads(threads: int = 1):
    """The estimator's 7 × 7 products in one BLAS thread: OpenBLAS's pool of one thread per core wakes
    and spins for products this small, and on a 2-core machine whose other core runs the planner and
    the log writer that costs the loop more than the products themselves. The planning cycle suffers
    more: the pool's threads compete with the log writer's zstd thread for the same core and lengthen
    the maps → command step's tail (the timings are in docs/journal.md).
    torch keeps its own intra-op threads. Returns threadpoolctl's limiter (process-wide; a context
    manager, or ``restore_original_limits()`` undoes it)."""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=threads, user_api="blas")


def in_onboard_blas_setup(fn):
    """``fn`` run under ``limit_blas_threads()`` (scoped: the caller's limit comes back afterwards) — how the
    lockstep drive and the replay borrow the onboard process's setup."""
    @functools.wraps(fn)
    def wrapped(*args, **kwargs):
        with limit_blas_threads():
            return fn(*args, **kwargs)

    return wrapped


def blas_threads() -> int | None:
    """The most threads any loaded BLAS library may use now (None: no BLAS loaded), as a run records the
    process setup it was timed under."""
    from threadpoolctl import threadpool_info

    counts = [int(lib["num_threads"]) for lib in threadpool_info() if lib.get("user_api") == "blas"]
    return max(counts) if counts else None


@dataclass
class LoopStats:
    cycles: int = 0
    overruns: int = 0
    cpu_ns: list[int] = field(default_factory=list)
    period_errors_ns: list[int] = field(default_factory=list)
    first_cycle_ns: int | None = None  # the clock when the first cycle's frames were sent (start-up timing)


def run_loop(controller, receiver, transmitter, period_ns: int, stop: threading.Event, notifier=None, log=None,
             duration_s: float | None = None, clock=time.monotonic_ns, keep_history: int = 100_000) -> LoopStats:
    stats = LoopStats()
    rk = RateKeeper(period_ns, clock=clock)
    end = None if duration_s is None else clock() + int(duration_s * 1e9)
    while not stop.is_set() and (end is None or clock() < end):
        t_cpu = time.thread_time_ns()
        now = clock()
        for msg in controller.step(receiver.drain(), now):
            transmitter.send(msg)
        cpu = time.thread_time_ns() - t_cpu
        if stats.first_cycle_ns is None:
            stats.first_cycle_ns = clock()
        if notifier is not None:
            notifier.loop_alive(now)
        lagging = rk.keep_time()
        controller.loop_overruns = rk.overruns
        err = rk.period_errors_ns[-1] if rk.period_errors_ns else 0
        if len(stats.cpu_ns) < keep_history:
            stats.cpu_ns.append(cpu)
            stats.period_errors_ns.append(err)
        if log is not None:
            log_records.write_timing(log, now, cpu, err, lagging, rk.overruns)
        stats.cycles += 1
    stats.overruns = rk.overruns
    return stats
