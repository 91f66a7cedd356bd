"""`offroad eval selection --jobs 2 [--ray local]`: each run's replay a task of its own (lab/cluster), giving
the replays and the table of the in-process run; a filled cache is read, not replayed; bad options refused."""

from __future__ import annotations

import numpy as np
import pytest

from lab.cluster import run_tasks
from offroad.main import main

FRAMES = 15  # of the 4 s runs' ~40 map stacks (10 Hz)
REPLAYS = ["run000_base_first15.npz", "run001_ramp_first15.npz"]
WALL_CLOCK = {"solve_ms"}  # how long each weight solve took on this machine: the one array that is not the drive's


def selection(logs, out, *extra: str) -> bytes:
    assert main(["eval", "selection", "--logs", str(logs), "--out", str(out), "--max-frames", str(FRAMES),
                 "--no-figures", "--no-progress", *extra]) == 0
    return (out / "selection.csv").read_bytes() + (out / "selection.md").read_bytes()


def replays(cache) -> dict[str, dict[str, np.ndarray]]:
    assert sorted(p.name for p in cache.iterdir()) == REPLAYS  # one file per run, no temporary left
    return {name: dict(np.load(cache / name)) for name in REPLAYS}


def assert_same_replays(a: dict, b: dict) -> None:
    for name in REPLAYS:
        assert sorted(a[name]) == sorted(b[name])
        for key in sorted(set(a[name]) - WALL_CLOCK):
            x, y = a[name][key], b[name][key]
            assert x.dtype == y.dtype and x.tobytes() == y.tobytes(), (name, key)  # to the bit
        assert np.array_equal(np.isnan(a[name]["solve_ms"]), np.isnan(b[name]["solve_ms"]))  # the same frames solved


def test_replays_on_the_pool_and_on_ray_are_the_in_process_ones_and_a_cache_is_reused(tiny_collection, tmp_path,
                                                                                      ray_local, monkeypatch):
    serial = selection(tiny_collection, tmp_path / "serial")
    pool = selection(tiny_collection, tmp_path / "pool", "--jobs", "2")
    ray = selection(tiny_collection, tmp_path / "ray", "--jobs", "2", "--ray", "local")
    assert serial == pool == ray  # the selection table (CSV and Markdown), byte for byte
    first = replays(tmp_path / "serial" / "replays")
    assert_same_replays(first, replays(tmp_path / "pool" / "replays"))
    assert_same_replays(first, replays(tmp_path / "ray" / "replays"))
    predicted = first[REPLAYS[0]]["predicted"]
    assert predicted.tolist() == [False] * 4 + [True] * 11  # a prediction needs T = 5 stacks: frames 4..14 of 15
    base = serial.decode().splitlines()[1].split(",")
    # evaluated: the frames after the first good solve (frame 4, the first with a prediction): 15 - 5 = 10
    assert (base[0], base[3]) == ("base", "10")  # scenario, frames

    # the pool's cache given to a new --out: every run is there, so no task (not even a pool) starts
    def no_sweep(*args, **kwargs):
        raise AssertionError("a replay ran although every run is in the cache")

    monkeypatch.setattr(run_tasks, "Sweep", no_sweep)
    cache = tmp_path / "pool" / "replays"
    stamps = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in cache.iterdir()}
    assert selection(tiny_collection, tmp_path / "again", "--jobs", "2", "--cache", str(cache)) == pool
    assert {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in cache.iterdir()} == stamps  # not rewritten
    assert not (tmp_path / "again" / "replays").exists()  # --cache: nothing under OUT


@pytest.mark.parametrize("option, value, words", [
    ("--jobs", "0", "argument --jobs: '0' must be at least 1"),
    ("--ray", "nowhere", "argument --ray: 'nowhere' is not 'local', 'auto' or HOST:PORT"),
    ("--ray", "127.0.0.1:70000", "argument --ray: '127.0.0.1:70000' is not 'local', 'auto' or HOST:PORT"),
])
def test_a_bad_jobs_or_ray_is_refused_by_name_before_any_replay(tmp_path, capsys, option, value, words):
    for command in (["eval", "selection", "--logs", str(tmp_path / "logs"), "--out", str(tmp_path / "out")],
                    ["eval", "prediction", "--dataset", str(tmp_path / "ds"), "--models", str(tmp_path / "m"),
                     "--out", str(tmp_path / "out")]):
        with pytest.raises(SystemExit) as stop:
            main([*command, option, value])
        assert stop.value.code == 2  # argparse's usage error, before anything is read
        err = capsys.readouterr().err
        assert words in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()
