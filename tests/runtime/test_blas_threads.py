"""The onboard process's BLAS setup (vehicle/runtime/realtime_loop.py): one thread, scoped where a
lockstep drive or a replay borrows it, and what was there before comes back."""

from __future__ import annotations

import numpy as np
from threadpoolctl import threadpool_limits

from vehicle.runtime.realtime_loop import blas_threads, limit_blas_threads


def test_the_limit_holds_inside_and_the_earlier_one_returns_after():
    np.dot(np.ones(4), np.ones(4))  # numpy's BLAS is loaded
    with threadpool_limits(limits=2, user_api="blas"):
        assert blas_threads() == 2  # the pool as a 2-core machine starts it
        with limit_blas_threads():
            assert blas_threads() == 1  # the real-time setup: one thread
            a = np.arange(9.0).reshape(3, 3)
            # the products still compute: rows (0,1,2)·(0,3,6) = 0 + 3 + 12 = 15
            assert (a @ a)[0, 0] == 15.0
        assert blas_threads() == 2  # restored on leaving


def test_the_count_is_none_without_blas(monkeypatch):
    import threadpoolctl

    monkeypatch.setattr(threadpoolctl, "threadpool_info", lambda: [{"user_api": "openmp", "num_threads": 4}])
    assert blas_threads() is None  # an OpenMP pool is not BLAS: nothing to report
