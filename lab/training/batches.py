"""Batches of consecutive samples that share their map stacks.

Sample k at frame i needs the stacks i − T + 1 … i of its run; its neighbour at i + 1 needs all but
one of the same. A batch is made of chunks of ``chunk_len`` consecutive samples (same run, frames one
apart) in shuffled order; the batch's distinct frames are loaded and encoded once and each sample's T
encodings are gathered from them (``BatchInputs.gather``) — the same numbers as encoding every sample's
T stacks on its own (the encoder sees one stack at a time), with about T times fewer encodings.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lab.dataset.dataset_files import DatasetFiles


@dataclass
class BatchInputs:
    frames: np.ndarray   # (U, C, ny, nx) float32: the distinct stacks of the batch
    gather: np.ndarray   # (B, T) int64: row of ``frames`` of each sample's stack t, oldest first
    samples: np.ndarray  # (B,) the dataset's sample indices


def consecutive_chunks(ds: DatasetFiles, idx: np.ndarray, chunk_len: int, offset: int = 0) -> list[np.ndarray]:
    """``idx`` cut into chunks of at most ``chunk_len`` samples, each of one run with frames one apart.
    ``offset`` shifts the cut points (a new one each epoch, so chunks do not always start alike)."""
    idx = np.asarray(idx)
    if len(idx) == 0:
        return []
    run, frame = ds.samples["run"][idx], ds.samples["frame"][idx]
    order = np.lexsort((frame, run))
    idx, run, frame = idx[order], run[order], frame[order]
    breaks = np.flatnonzero((np.diff(run) != 0) | (np.diff(frame) != 1)) + 1
    chunks = []
    for seg in np.split(idx, breaks):
        cuts = np.arange(offset % chunk_len or chunk_len, len(seg), chunk_len) if len(seg) > chunk_len else []
        chunks.extend(np.split(seg, cuts))
    return [c for c in chunks if len(c)]


def epoch_chunk_batches(ds: DatasetFiles, idx: np.ndarray, chunk_len: int, chunks_per_batch: int,
                        rng: np.random.Generator) -> list[list[np.ndarray]]:
    """The training batches of one epoch as their chunks: chunks shuffled with ``rng``, ``chunks_per_batch``
    per batch (several training processes deal each batch's chunks out: lab/training/distributed.py)."""
    chunks = consecutive_chunks(ds, idx, chunk_len, int(rng.integers(chunk_len)))
    order = rng.permutation(len(chunks))
    return [[chunks[j] for j in order[k:k + chunks_per_batch]] for k in range(0, len(order), chunks_per_batch)]


def epoch_batches(ds: DatasetFiles, idx: np.ndarray, chunk_len: int, chunks_per_batch: int,
                  rng: np.random.Generator) -> list[np.ndarray]:
    """The training batches of one epoch, each its chunks' samples in one array."""
    return [np.concatenate(b) for b in epoch_chunk_batches(ds, idx, chunk_len, chunks_per_batch, rng)]


def batch_inputs(ds: DatasetFiles, samples: np.ndarray, channel_index: list[int]) -> BatchInputs:
    t = ds.config.history_steps
    run = ds.samples["run"][samples].astype(np.int64)
    frame = ds.samples["frame"][samples].astype(np.int64)
    need_frame = frame[:, None] + np.arange(-t + 1, 1)[None, :]              # (B, T)
    key = run[:, None] * (1 << 32) + need_frame
    unique, inverse = np.unique(key, return_inverse=True)
    out = np.empty((len(unique), len(channel_index), *ds.map_shape), dtype=np.float32)
    for u, k in enumerate(unique):
        out[u] = ds.frames[int(k >> 32)][int(k & 0xFFFFFFFF), channel_index]
    return BatchInputs(out, inverse.reshape(key.shape), np.asarray(samples))


def mirror_frames(frames: np.ndarray) -> np.ndarray:
    """The maps mirrored about the ego's x axis: rows (y) reversed. The grid spans y symmetrically
    (−32 … 32 m), so row j's centre y_j maps to row ny − 1 − j at −y_j."""
    return np.ascontiguousarray(frames[..., ::-1, :])


def mirror_points(xy: np.ndarray) -> np.ndarray:
    """Points (…, 2) mirrored about the x axis: y negated."""
    out = np.array(xy, dtype=np.float32, copy=True)
    out[..., 1] *= -1.0
    return out
