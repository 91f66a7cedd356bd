"""Writing a command's output: never over one of its inputs, never over an existing output without
``--force``, and atomically.

Three rules, the same for every `offroad` command that writes a file or a directory:

- An output that is one of the command's inputs (the same file: same device and inode, through any
  link or spelling; or a directory that holds an input) is refused, with or without ``--force``.
- An existing output is refused unless the user passed ``--force``; so is a non-empty output directory.
- The output is written under a temporary name in its own directory (``.NAME.<pid>.tmp``, the suffix
  kept at the end: ``.run.4242.tmp.mcap``), made durable (fsync) and renamed into place only when it
  is complete. A write that fails removes the temporary; an existing output stays as it was.

``check_output`` / ``check_output_directory`` apply the first two rules (so a command can refuse before
its work starts); ``output_file`` and ``output_directory`` apply all three; ``atomic_path``,
``atomic_write_text`` and ``save_figure`` the third alone, for a file inside an output directory already
checked. Refusals are ``OutputError``, a ValueError: `offroad` prints ``offroad CMD: error: ...`` and
exits 2.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterable, Iterator
from contextlib import contextmanager, suppress
from pathlib import Path

TMP_MARK = ".tmp"


class OutputError(ValueError):
    """An output the command refuses to write; the message names the output, and the input it would
    write over or the option that allows it."""


def temporary_path(path: str | Path) -> Path:
    """The temporary name ``path`` is written under: hidden, in the same directory (so the rename is
    atomic), with this process's id, and the suffix last (writers that go by the suffix still work)."""
    path = Path(path)
    return path.with_name(f".{path.stem}.{os.getpid()}{TMP_MARK}{path.suffix}")


def temporary_directory_path(path: str | Path) -> Path:
    """The temporary name an output directory is built under, beside it."""
    path = Path(path)
    return path.with_name(f".{path.name}.{os.getpid()}{TMP_MARK}")


def _paths(inputs: Iterable[str | Path | None]) -> list[Path]:
    return [Path(p) for p in inputs if p is not None]


def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist: not the same file
        return False


def _inside(inner: Path, outer: Path) -> bool:
    return inner.resolve().is_relative_to(outer.resolve())


def check_output(path: str | Path, inputs: Iterable[str | Path | None] = (), force: bool = False,
                 option: str = "--out") -> Path:
    """``path`` as an output file of a command reading ``inputs``; OutputError where it is one of the
    inputs (even with ``force``), is a directory, or exists and ``force`` is not set."""
    path = Path(path)
    for source in _paths(inputs):
        if _same_file(path, source):
            raise OutputError(f"{option} {path} is the input {source}: an output is never written over its "
                              f"input, --force or not; name another file")
    if path.is_dir():
        raise OutputError(f"{option} {path} is a directory; name a file")
    if (path.exists() or path.is_symlink()) and not force:
        raise OutputError(f"{option} {path} exists: pass --force to replace it")
    return path


def check_output_directory(path: str | Path, inputs: Iterable[str | Path | None] = (), force: bool = False,
                           option: str = "--out", replaced: bool = True) -> Path:
    """``path`` as an output directory; OutputError where it is one of the ``inputs`` (even with
    ``force``), is a file, or is not empty and ``force`` is not set. ``replaced``: the command replaces
    the directory as a whole, so a directory that holds an input is refused too (replacing it would
    delete that input); else the command writes its files into it and keeps the others."""
    path = Path(path)
    for source in _paths(inputs):
        if _same_file(path, source) or (replaced and source.exists() and path.exists() and _inside(source, path)):
            raise OutputError(f"{option} {path} is or holds the input {source}: an output is never written over "
                              f"its input, --force or not; name another directory")
    if path.exists() and not path.is_dir():
        raise OutputError(f"{option} {path} is a file, not a directory")
    if path.is_dir() and any(path.iterdir()) and not force:
        kept = "" if replaced else " (its files of this command's names are replaced, the rest kept)"
        raise OutputError(f"{option} {path} exists and is not empty: pass --force to replace it{kept}")
    return path


def _fsync(path: Path, directory: bool = False) -> None:
    fd = os.open(path, os.O_RDONLY | (os.O_DIRECTORY if directory else 0))
    try:
        os.fsync(fd)
    except OSError:
        if not directory:  # a directory's fsync is not supported everywhere; a file's must succeed
            raise
    finally:
        os.close(fd)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        with suppress(FileNotFoundError):
            path.unlink()


@contextmanager
def atomic_path(path: str | Path, fsync: bool = True) -> Iterator[Path]:
    """Yield the temporary name for ``path`` to be written under; when the block ends, fsync it and
    rename it over ``path``. An exception in the block removes the temporary and leaves ``path`` as it
    was. No policy: the caller has checked ``path`` (check_output) or owns its directory."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_path(path)
    _remove(tmp)  # a leftover of a killed writer that had this process id
    try:
        yield tmp
        if not tmp.exists():
            raise OutputError(f"{path}: nothing was written")
        if fsync:
            _fsync(tmp)
        os.replace(tmp, path)
    except BaseException:
        _remove(tmp)
        raise
    if fsync:
        _fsync(path.parent, directory=True)


def atomic_write_text(path: str | Path, text: str) -> Path:
    """``path`` written whole with ``text`` (UTF-8) through a temporary name."""
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path


def save_figure(figure, path: str | Path, **savefig_options) -> Path:
    """A matplotlib figure saved to ``path`` through a temporary name, in the format of its suffix
    (PNG where it has none; the name is kept as given)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        figure.savefig(tmp, format=path.suffix[1:].lower() or "png", **savefig_options)
    return path


@contextmanager
def output_file(path: str | Path, inputs: Iterable[str | Path | None] = (), force: bool = False,
                option: str = "--out") -> Iterator[Path]:
    """check_output, then atomic_path: yield the temporary name to write ``path`` under."""
    with atomic_path(check_output(path, inputs, force, option)) as tmp:
        yield tmp


@contextmanager
def output_directory(path: str | Path, inputs: Iterable[str | Path | None] = (), force: bool = False,
                     option: str = "--out") -> Iterator[Path]:
    """check_output_directory, then yield an empty temporary directory beside ``path`` to build the
    output in. When the block ends its files are made durable and it takes the place of ``path``: an
    existing directory is renamed aside, the new one renamed in, the old one removed (a crash between
    the two renames leaves the old one as ``.NAME.<pid>.old``). An exception in the block removes the
    temporary directory and leaves ``path`` as it was."""
    path = check_output_directory(path, inputs, force, option)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_directory_path(path)
    _remove(tmp)
    tmp.mkdir()
    try:
        yield tmp
        _replace_with(path, tmp)
    except BaseException:
        _remove(tmp)
        raise


def resumable_directory_path(path: str | Path) -> Path:
    """The directory a resumable output is built in, beside it: one name whatever the process (so a later
    run finds it), marked temporary."""
    path = Path(path)
    return path.with_name(f".{path.name}.build{TMP_MARK}")


@contextmanager
def resumable_output_directory(path: str | Path, inputs: Iterable[str | Path | None] = (), force: bool = False,
                               resume: bool = False, option: str = "--out",
                               finished_pieces: str = "**/*") -> Iterator[Path]:
    """As output_directory, but the directory it yields (resumable_directory_path) outlives a failure that
    leaves finished pieces in it (files matching the glob ``finished_pieces``), and ``resume`` continues in it;
    a failure before any piece was finished leaves nothing behind. Without ``resume`` an earlier one is
    removed first. It takes the place of ``path`` when the block ends."""
    path = check_output_directory(path, inputs, force, option)
    path.parent.mkdir(parents=True, exist_ok=True)
    work = resumable_directory_path(path)
    if not resume:
        _remove(work)
    work.mkdir(exist_ok=True)
    try:
        yield work
    except BaseException:
        if not any(p.is_file() for p in work.glob(finished_pieces)):
            _remove(work)  # nothing to resume from: no leftovers
        raise
    _replace_with(path, work)


def _replace_with(path: Path, tmp: Path) -> None:
    """``tmp``'s files made durable, then ``tmp`` renamed to ``path``: an existing ``path`` renamed aside
    first and removed after (a crash between the two renames leaves it as ``.NAME.<pid>.old``)."""
    for root, _, files in os.walk(tmp):
        for name in files:
            _fsync(Path(root) / name)
        _fsync(Path(root), directory=True)
    old = None
    if path.exists():
        old = path.with_name(f".{path.name}.{os.getpid()}.old")
        _remove(old)
        os.rename(path, old)
    try:
        os.rename(tmp, path)
    except BaseException:
        if old is not None:
            os.rename(old, path)
        raise
    _fsync(path.parent, directory=True)
    if old is not None:
        _remove(old)
