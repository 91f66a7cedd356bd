"""Train / validation split by blocks of time, so neighbouring frames never straddle it.

Consecutive 10 Hz samples are nearly the same picture: a random split would put a frame's twin in the
other set and measure memory, not prediction. Instead each run's time is cut into blocks of
``block_s``; every k-th block of all runs in order (k = round(1 / fraction), from an offset drawn with
the seed below min(k, number of blocks), so a short collection still holds one out) is validation. A
sample belongs to the block of its time t0 and spans its past (the T map stacks and the ego history)
and its 6 s future; a sample whose span reaches into a block of the other split is dropped (counted in
the manifest), so no two kept samples in different splits share a frame or a point of their futures.
Spans across two blocks of the same split are kept.

With ``run_group`` (the builder passes each run's scenario) the blocks are counted within each group —
every k-th block of that group's runs in order, from an offset drawn per group — so every scenario with
a block holds about the same share out. Counted over all runs in order, k (20 at 5 %) can alias with the
collection's cycle over the scenarios (about 18 blocks of 30 s per pass over the six) and leave whole
scenarios without a validation sample.
"""

from __future__ import annotations

import numpy as np

TRAIN, VALIDATION = 0, 1


def block_split(t0_ns: np.ndarray, run_index: np.ndarray, run_start_ns: np.ndarray, past_ns: int, future_ns: int,
                block_s: float, fraction: float, seed: int,
                run_group: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(split per sample: TRAIN / VALIDATION / −1 dropped, global block index per sample).

    ``run_group`` (one integer per run, e.g. its scenario): blocks are counted, and the held-out offset
    drawn, within each group; None: one group of all runs."""
    if not 0.0 < fraction < 1.0:
        raise ValueError(f"validation fraction must be in (0, 1), got {fraction}")
    if not block_s > 0:
        raise ValueError(f"block_s must be > 0, got {block_s}")
    block_ns = int(block_s * 1e9)
    rel = t0_ns - run_start_ns[run_index]
    local = rel // block_ns
    blocks_per_run = np.zeros(len(run_start_ns), dtype=np.int64)  # a run without samples has none
    np.maximum.at(blocks_per_run, run_index, local + 1)
    first = np.concatenate([[0], np.cumsum(blocks_per_run)[:-1]]) if len(blocks_per_run) else np.zeros(0, np.int64)
    block = first[run_index] + local
    every = max(2, int(round(1.0 / fraction)))
    groups = np.zeros(len(blocks_per_run), dtype=np.int64) if run_group is None else np.asarray(run_group)
    if groups.shape != blocks_per_run.shape:
        raise ValueError(f"run_group needs one entry per run ({len(blocks_per_run)}), got shape {groups.shape}")
    # each run's first block counted within its group, and each group's offset (one draw per group, in
    # the order of the group values; a single group draws exactly what the ungrouped split drew)
    group_first = np.zeros(len(blocks_per_run), dtype=np.int64)
    offset_of_run = np.zeros(len(blocks_per_run), dtype=np.int64)
    rng = np.random.default_rng(seed)
    for g in np.unique(groups):
        members = np.flatnonzero(groups == g)
        counts = blocks_per_run[members]
        group_first[members] = np.concatenate([[0], np.cumsum(counts)[:-1]])
        offset_of_run[members] = int(rng.integers(max(1, min(every, int(counts.sum())))))

    sample_first, sample_offset = group_first[run_index], offset_of_run[run_index]

    def split_of(local_block):
        return np.where((sample_first + local_block) % every == sample_offset, VALIDATION, TRAIN)

    split = split_of(local)
    first_touched = np.maximum((rel - past_ns) // block_ns, 0)
    last_touched = (rel + future_ns) // block_ns
    # the span covers blocks first_touched … last_touched; with blocks longer than the span that is at most
    # one neighbour on each side, and every block between them is checked below
    clean = np.ones(len(block), dtype=bool)
    for d in range(0, int((past_ns + future_ns) // block_ns) + 2):
        b = first_touched + d
        inside = b <= last_touched
        clean &= ~inside | (split_of(b) == split)
    return np.where(clean, split, -1), block
