"""Module-level tasks for the sweep tests (a spawned process or a Ray worker imports them by name)."""

from __future__ import annotations

import os
from pathlib import Path


def square(x: int) -> dict:
    return {"x": x, "square": x * x, "pid": os.getpid()}


def attempt(item: tuple[str, int, int]) -> dict:
    """Record this attempt in ``item[0]``; the worker process dies (os._exit, no cleanup: as a kill does) in
    the first ``item[2]`` attempts of task ``item[1]``, and returns on a later one."""
    directory, x, deaths = item
    tries = sorted(Path(directory).glob(f"attempt_{x}_*"))
    (Path(directory) / f"attempt_{x}_{len(tries)}").touch()
    if len(tries) < deaths:
        os._exit(9)
    return {"x": x, "attempts": len(tries) + 1}


def fail(x: int) -> dict:
    raise ValueError(f"task {x} refuses")
