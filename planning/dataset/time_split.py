"""Train / validation split by blocks of time, so neighbouring frames never straddle it.

Consecutive 10 Hz samples are nearly the same picture: a random split would put a frame's twin in the
other set and measure memory, not prediction. Instead each run's time is cut into blocks of
``block_s``; every k-th block of all runs in order (k = round(1 / fraction), from an offset drawn with
the seed below min(k, number of blocks), so a short collection still holds one out) is validation. A
sample belongs to the block of its time t0 and spans its past (the T map stacks and the ego history)
and its 6 s future; a sample whose span reaches into a block of the other split is dropped (counted in
the manifest), so no two kept samples in different splits share a frame or a point of their futures.
Spans across two blocks of the same split are kept.
"""

from __future__ import annotations

import numpy as np

TRAIN, VALIDATION = 0, 1


def block_split(t0_ns: np.ndarray, run_index: np.ndarray, run_start_ns: np.ndarray, past_ns: int, future_ns: int,
                block_s: float, fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(split per sample: TRAIN / VALIDATION / −1 dropped, global block index per sample)."""
    if not 0.0 < fraction < 1.0:
        raise ValueError(f"validation fraction must be in (0, 1), got {fraction}")
    if not block_s > 0:
        raise ValueError(f"block_s must be > 0, got {block_s}")
    block_ns = int(block_s * 1e9)
    rel = t0_ns - run_start_ns[run_index]
    local = rel // block_ns
    blocks_per_run = np.zeros(int(run_index.max()) + 1 if len(run_index) else 0, dtype=np.int64)
    np.maximum.at(blocks_per_run, run_index, local + 1)
    first = np.concatenate([[0], np.cumsum(blocks_per_run)[:-1]]) if len(blocks_per_run) else np.zeros(0, np.int64)
    block = first[run_index] + local
    every = max(2, int(round(1.0 / fraction)))
    offset = int(np.random.default_rng(seed).integers(max(1, min(every, int(blocks_per_run.sum())))))
    def split_of(b):
        return np.where(b % every == offset, VALIDATION, TRAIN)

    split = split_of(block)
    first_touched = first[run_index] + np.maximum((rel - past_ns) // block_ns, 0)
    last_touched = first[run_index] + (rel + future_ns) // block_ns
    # the span covers blocks first_touched … last_touched; with blocks longer than the span that is at most
    # one neighbour on each side, and every block between them is checked below
    clean = np.ones(len(block), dtype=bool)
    for d in range(0, int((past_ns + future_ns) // block_ns) + 2):
        b = first_touched + d
        inside = b <= last_touched
        clean &= ~inside | (split_of(b) == split)
    return np.where(clean, split, -1), block
