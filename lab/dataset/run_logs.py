"""Which MCAP files make one run: a log rotates by size, so a run is the files ``PREFIX_NNN.mcap``.

``offroad collect`` writes DIR/collection.json with each run's scenario and files; a directory given
with one is read through it. Any other directory or file is grouped by name: files that differ only in
the trailing ``_NNN`` index are one run, in index order; the scenario is the name's part before the
timestamp (``collect_003_rough_20261214T025031_000.mcap`` -> ``rough``), where it names a built-in one.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

from lab.dataset.dataset_config import DatasetError

_INDEXED = re.compile(r"^(?P<stem>.+)_(?P<index>\d{3})\.mcap$")
_STAMP = re.compile(r"_\d{8}T\d{6}$")


@dataclass(frozen=True)
class RunLogs:
    name: str  # the run's file stem without the index
    scenario: str  # "" where the name does not say
    files: tuple[Path, ...]


def discover_runs(paths, scenario_names=()) -> list[RunLogs]:
    """The runs in ``paths`` (MCAP files and directories), sorted by name. Raises DatasetError for a path
    that does not exist, a directory without logs, or a collection.json that lists a missing file."""
    runs: dict[str, RunLogs] = {}
    loose: list[Path] = []
    for p in map(Path, paths):
        if not p.exists():
            raise DatasetError(f"{p}: no such file or directory")
        if p.is_dir():
            index = p / "collection.json"
            if index.exists():
                for run in _from_collection(index):
                    _add(runs, run)
                continue
            found = sorted(p.glob("*.mcap"))
            if not found:
                raise DatasetError(f"{p}: no .mcap logs in this directory")
            loose.extend(found)
        else:
            loose.append(p)
    for run in _grouped(loose, scenario_names):
        _add(runs, run)
    if not runs:
        raise DatasetError(f"no logs in {', '.join(map(str, paths))}")
    return [runs[k] for k in sorted(runs)]


def _add(runs: dict[str, RunLogs], run: RunLogs) -> None:
    """Add ``run``; the same files named twice (a directory and a file in it) count once, other files of
    the same run name are refused — their frames would share one dataset file."""
    have = runs.get(run.name)
    if have is None:
        runs[run.name] = run
    elif [f.resolve() for f in have.files] != [f.resolve() for f in run.files]:
        raise DatasetError(f"runs named alike in different places: {run.name} ({have.files[0].parent} and "
                           f"{run.files[0].parent}) — their frames would share one file; rename one collection's "
                           f"files or build them into separate datasets")


def _from_collection(index: Path) -> list[RunLogs]:
    try:
        data = json.loads(index.read_text())
        entries = data["runs"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise DatasetError(f"{index}: not a collection index ({type(exc).__name__}: {exc})") from exc
    out = []
    for e in entries:
        files = []
        for f in e.get("files", []):
            f = Path(f)
            if not f.exists() and (index.parent / f.name).exists():
                f = index.parent / f.name  # the collection was moved: its files lie beside the index
            if not f.exists():
                raise DatasetError(f"{index}: run {e.get('run')} lists {f}, which does not exist")
            files.append(f)
        if files:
            out.append(RunLogs(_stem(files[0]), str(e.get("scenario", "")), tuple(files)))
    return out


def _stem(path: Path) -> str:
    m = _INDEXED.match(path.name)
    return m.group("stem") if m else path.stem


def _grouped(files: list[Path], scenario_names) -> list[RunLogs]:
    groups: dict[str, list[tuple[int, Path]]] = {}
    for f in files:
        m = _INDEXED.match(f.name)
        stem, index = (m.group("stem"), int(m.group("index"))) if m else (f.stem, 0)
        groups.setdefault(str(f.parent / stem), []).append((index, f))
    out = []
    for key, members in groups.items():
        stem = Path(key).name
        bare = _STAMP.sub("", stem)
        scenario = next((s for s in scenario_names if bare == s or bare.endswith("_" + s)), "")
        out.append(RunLogs(stem, scenario, tuple(f for _, f in sorted(members))))
    return out
