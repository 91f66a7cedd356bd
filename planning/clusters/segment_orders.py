"""The farthest-point order of every bin's segments, computed once and kept in a file.

Ordering the segments (diverse_subset.py) is nearly all of a warm-up — ~10 s of the shipped tracked
library's 45 bins at 0.1 s starts, against ~0.2 s to generate the segments themselves — and it depends
only on the library's primitives and the configuration's generation fields (``ORDER_FIELDS``). So the
orders are stored per library content and configuration: the SHA-256 of both (``orders_key``) names the
file and is checked inside it, and a warm-up that finds the file regenerates the segments and takes their
order from it instead of computing it (``BehaviourClusters.warm_up``): the same segments in the same order.

Files: one ``.npz`` (no pickles) per key, ``<vehicle>-<key[:16]>.npz``. Those of the shipped libraries with
the primitive planner's configuration ship with the package in ``data/`` (``offroad primitives segments``
writes them); others go to a cache directory where one is configured (``cache_directory``).
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np

FORMAT_VERSION = 1
# The configuration fields the segments and their order depend on (not the cap, the start filter, the
# start point: those only select and place rows of a built bin).
ORDER_FIELDS = ("duration_s", "dt_s", "start_step_s", "extension", "dedup_tolerance_m", "dedup_sample_step_s")
SHIPPED_DIR = Path(__file__).resolve().parent / "data"
CACHE_ENV = "OFFROAD_CACHE_DIR"


def orders_key(library, config) -> str:
    """SHA-256 (hex) of what a bin's segments and their order are made of: the library's primitives, time
    grid, feasibility, end bins, bins and each bin's primitives, and ``config``'s ``ORDER_FIELDS``."""
    h = hashlib.sha256(f"offroad segment orders v{FORMAT_VERSION}\n".encode())
    fields = {name: getattr(config, name) for name in ORDER_FIELDS}
    h.update(json.dumps(fields, sort_keys=True).encode())
    speed_bins = np.asarray(library.speed_bins_mps, dtype=np.float64)
    curvature_bins = np.asarray(library.curvature_bins_per_m, dtype=np.float64)
    for a in (np.asarray(library.states, dtype=np.float64), np.asarray(library.t_s, dtype=np.float64),
              np.asarray(library.feasible, dtype=bool), np.asarray(library.end_bin, dtype=np.int64),
              speed_bins, curvature_bins):
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
    for si in range(len(speed_bins)):
        for ci in range(len(curvature_bins)):
            h.update(np.asarray(library.for_bin(si, ci), dtype=np.int64).tobytes() + b";")
    return h.hexdigest()


def orders_file(directory: str | Path, vehicle: str, key: str) -> Path:
    """Where the orders of ``key`` are kept in ``directory``."""
    return Path(directory) / f"{vehicle or 'library'}-{key[:16]}.npz"


def cache_directory(environ=os.environ) -> Path | None:
    """The directory that orders computed at start are written to: ``OFFROAD_CACHE_DIR``, else systemd's
    ``CACHE_DIRECTORY`` (the unit's ``CacheDirectory=``); None where neither is set (nothing is written)."""
    for name in (CACHE_ENV, "CACHE_DIRECTORY"):
        value = environ.get(name)
        if value:
            return Path(value.split(":")[0])
    return None


def load_orders(path: str | Path, key: str) -> dict[tuple[int, int], tuple[np.ndarray, int]] | None:
    """{bin: (order, segments generated)} from ``path``; None where the file is missing, unreadable, of
    another format or of another key (then the orders are computed)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            if int(z["format_version"]) != FORMAT_VERSION or str(z["key"]) != key:
                return None
            bins, counts, generated, order = z["bins"], z["counts"], z["generated"], z["order"]
    except (OSError, KeyError, ValueError, zipfile.BadZipFile, EOFError):
        return None
    if not (bins.shape == (len(counts), 2) and generated.shape == counts.shape and counts.sum() == len(order)):
        return None
    ends = np.cumsum(counts)
    return {(int(b[0]), int(b[1])): (order[end - count:end].astype(np.intp), int(made))
            for b, count, made, end in zip(bins, counts, generated, ends)}


def save_orders(path: str | Path, key: str, orders: dict[tuple[int, int], tuple[np.ndarray, int]]) -> Path:
    """Write {bin: (order, segments generated)} to ``path`` (through a temporary file, so a reader never
    sees half a file). Returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    keys = sorted(orders)
    parts = [np.asarray(orders[b][0], dtype=np.int32) for b in keys]
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem, suffix=".tmp.npz")
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez_compressed(
                f, format_version=np.array(FORMAT_VERSION, np.int32), key=np.array(key),
                bins=np.array(keys, dtype=np.int16).reshape(len(keys), 2),
                counts=np.array([len(p) for p in parts], dtype=np.int32),
                generated=np.array([orders[b][1] for b in keys], dtype=np.int32),
                order=np.concatenate(parts) if parts else np.zeros(0, np.int32))
        os.chmod(tmp, 0o644)  # mkstemp's 0600 would keep the package's or the service's other readers out
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
