"""Shared by the bench scripts (run as `python bench/<script>.py`, so this directory is on sys.path)."""

from __future__ import annotations

import time

import numpy as np


def timed(fn, repeats: int, warmup: int = 5) -> np.ndarray:
    """Milliseconds of ``repeats`` calls of ``fn`` after ``warmup`` untimed ones (caches, allocator)."""
    for _ in range(warmup):
        fn()
    out = np.empty(repeats)
    for k in range(repeats):
        t0 = time.perf_counter()
        fn()
        out[k] = (time.perf_counter() - t0) * 1e3
    return out
