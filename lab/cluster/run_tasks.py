"""`run_tasks`: a fixed list of tasks, each writing its own output file, skipped on ``resume`` once written.

Each item's task runs ``fn(item)`` in a worker (a pool process or a Ray task, lab/cluster/sweep.py) and
writes the JSON of its return value to ``resume_dir / name_of(item) + ".json"`` — through a temporary name
renamed into place (foundation/output_file.py), so a file that exists is complete. The worker returns only
the file's name: the driver reads the outputs from the shared directory, never through its own memory or
Ray's object store. With ``resume`` the items whose file exists are not run again.

`run_each` is the window under it, for tasks that write their own output (a replay's arrays, a model's
directory) and return only its name: ``fn(*args)`` for each tuple of arguments, as many in flight as
the sweep has slots.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from pathlib import Path

from foundation.output_file import atomic_write_text
from lab.cluster.sweep import Sweep


def run_and_store(fn: Callable, item, path: str) -> str:
    """Run ``fn(item)`` here and write its result's JSON to ``path`` (atomically); the file's name."""
    atomic_write_text(path, json.dumps(fn(item), indent=1))
    return Path(path).name


def run_tasks(fn: Callable, items: Iterable, resume_dir: Path, name_of: Callable[[object], str], jobs: int = 1,
              ray_address: str | None = None, resume: bool = False,
              on_done: Callable[[object], None] | None = None) -> list:
    """The results of ``fn`` over ``items``, in their order (each read back from its file in
    ``resume_dir``); ``resume``: an item whose file is there is read, not run. ``on_done(item)`` after each
    task finishes (progress). ``ValueError`` when two items share a name."""
    items = list(items)
    names = [name_of(item) + ".json" for item in items]
    if len(set(names)) != len(names):
        raise ValueError(f"run_tasks: task names repeat ({len(names) - len(set(names))} duplicates)")
    resume_dir = Path(resume_dir)
    resume_dir.mkdir(parents=True, exist_ok=True)
    if not resume:
        for name in names:
            (resume_dir / name).unlink(missing_ok=True)
    to_run = [i for i, name in enumerate(names) if not (resume_dir / name).exists()]
    run_each(run_and_store, [(fn, items[i], str(resume_dir / names[i])) for i in to_run], jobs, ray_address,
             on_done=None if on_done is None else lambda k: on_done(items[to_run[k]]))
    return [json.loads((resume_dir / name).read_text()) for name in names]


def run_each(fn: Callable, arguments: Iterable[tuple], jobs: int = 1, ray_address: str | None = None,
             on_done: Callable[[int], None] | None = None) -> list:
    """``fn(*args)`` for each tuple in ``arguments`` on a `Sweep` (``jobs`` at a time on the pool, or Ray
    tasks), their small return values in the tuples' order; ``on_done(k)`` as the k-th finishes. Nothing
    is started (not even Ray) when there is nothing to run."""
    arguments = list(arguments)
    results: list = [None] * len(arguments)
    if not arguments:
        return results
    with Sweep(jobs, ray_address) as sweep:
        queue = iter(range(len(arguments)))
        for k in queue:
            sweep.submit(k, fn, *arguments[k])
            if sweep.in_flight >= sweep.slots:
                break
        while sweep.in_flight:
            k, result = sweep.next_completed()
            results[k] = result
            if on_done is not None:
                on_done(k)
            nxt = next(queue, None)
            if nxt is not None:
                sweep.submit(nxt, fn, *arguments[nxt])
    return results
