"""`offroad primitives build` argument contract (offroad/commands/primitives.py)."""

import argparse

import pytest

from offroad.commands import primitives as cli_primitives


def _parser():
    p = argparse.ArgumentParser(prog="offroad primitives")
    cli_primitives.add_arguments(p)
    return p


def test_build_arguments():
    args = _parser().parse_args(["build", "--vehicle", "wheeled", "--out", "x.npz", "--workers", "1"])
    assert (args.primitives_command, args.vehicle, str(args.out), args.workers) == ("build", "wheeled", "x.npz", 1)
    defaults = _parser().parse_args(["build", "--vehicle", "tracked"])
    assert defaults.out is None and defaults.workers == 2 and not defaults.no_progress


@pytest.mark.parametrize("argv", [[], ["build"], ["build", "--vehicle", "hover"], ["rebuild", "--vehicle", "tracked"]])
def test_bad_command_lines_exit(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        _parser().parse_args(argv)
    assert exc.value.code == 2


def test_bad_worker_count_is_named_before_building():
    args = _parser().parse_args(["build", "--vehicle", "tracked", "--workers", "0"])
    with pytest.raises(ValueError, match="--workers must be ≥ 1, got 0"):
        cli_primitives.run(args)


def test_segments_arguments_and_a_library_of_ones_own_needs_somewhere_to_go(monkeypatch):
    args = _parser().parse_args(["segments", "--vehicle", "tracked"])
    assert (args.primitives_command, args.vehicle, args.library, args.out) == ("segments", "tracked", None, None)
    monkeypatch.delenv("OFFROAD_CACHE_DIR", raising=False)
    monkeypatch.delenv("CACHE_DIRECTORY", raising=False)
    own = _parser().parse_args(["segments", "--vehicle", "tracked", "--library", "mine.npz"])
    with pytest.raises(ValueError, match="--out: where to write the orders"):
        cli_primitives.run(own)
