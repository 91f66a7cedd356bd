"""`offroad dataset build --ray local`: the dataset the pool builds, array for array and to the bit, and a
build stopped part way resumes from the parts it left."""

from __future__ import annotations

import json

import numpy as np
import pytest

from foundation.output_file import resumable_directory_path
from lab.dataset import dataset_builder
from lab.dataset.dataset_files import DatasetFiles
from lab.dataset.run_part import PARTS
from offroad.main import main
from tests.cluster.collections import TINY_SIM

# A 12 s run's samples start within its first 6 s (each needs 6 s of future): one 10 s block per run. Every
# 2nd block of the collection held out: one run's block trains, the other's validates, and no span crosses.
SPLIT = ["--block-s", "10", "--validation-fraction", "0.5", "--split-by", "collection", "--no-progress"]


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """Two 12 s drives (base, ramp) on 100 m worlds: --minutes 0.3 = 18 s; both start at once, and after the
    first 12 s + 12 s expected in flight >= 18 s no third starts."""
    root = tmp_path_factory.mktemp("logs")
    (root / "sim.toml").write_text(TINY_SIM)
    out = root / "collect"
    assert main(["collect", "--scenarios", "base", "ramp", "--minutes", "0.3", "--max-run-time", "12",
                 "--out", str(out), "--config", str(root / "sim.toml"), "--jobs", "2", "--no-progress"]) == 0
    return out


def build(logs, out, *extra: str) -> DatasetFiles:
    assert main(["dataset", "build", str(logs), "--out", str(out), *SPLIT, *extra]) == 0
    return DatasetFiles(out)


def assert_same_dataset(a: DatasetFiles, b: DatasetFiles) -> None:
    """Every sample array and every run's frames equal to the bit; the manifests equal (they hold no
    wall-clock field: configuration, counts, drops, mode seconds, the source files)."""
    assert a.manifest == b.manifest
    assert sorted(a.samples) == sorted(b.samples)
    for key in a.samples:
        assert a.samples[key].dtype == b.samples[key].dtype
        assert a.samples[key].tobytes() == b.samples[key].tobytes(), key
    assert len(a.frames) == len(b.frames) == 2
    for fa, fb in zip(a.frames, b.frames):
        assert fa.dtype == fb.dtype == np.float16 and fa.tobytes() == fb.tobytes()


def test_the_dataset_built_on_ray_local_mode_is_the_pools_and_the_serial_builds(logs, tmp_path, ray_local):
    serial = build(logs, tmp_path / "serial")
    pool = build(logs, tmp_path / "pool", "--jobs", "2")
    ray = build(logs, tmp_path / "ray", "--jobs", "2", "--ray", "local")
    m = serial.manifest
    assert [r["scenario"] for r in m["runs"]] == ["base", "ramp"]  # one part per run, merged in run order
    assert all(r["samples"] > 0 for r in m["runs"])
    # the kept samples are the runs' samples less those whose span reaches into the other split
    assert m["samples"]["train"] + m["samples"]["validation"] == (
        sum(r["samples"] for r in m["runs"]) - m["dropped"]["spanning_into_the_other_split"])
    assert m["samples"]["train"] > 0 and m["samples"]["validation"] > 0
    assert_same_dataset(serial, pool)
    assert_same_dataset(pool, ray)
    assert not (tmp_path / "ray" / PARTS).exists()  # the parts are merged away
    assert not resumable_directory_path(tmp_path / "ray").exists()


def test_a_stopped_build_resumes_from_the_parts_it_left(logs, tmp_path, monkeypatch):
    whole = build(logs, tmp_path / "whole")
    out = tmp_path / "resumed"
    work = resumable_directory_path(out)

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt  # Ctrl-C after every run's part is written, before the merge

    monkeypatch.setattr(dataset_builder, "merge_parts", interrupted)
    assert main(["dataset", "build", str(logs), "--out", str(out), *SPLIT]) == 130
    monkeypatch.undo()
    assert not out.exists()  # nothing in place of the dataset until it is complete
    first, second = sorted((work / PARTS).glob("*.json"))
    second.unlink()  # as if the second run's task had not finished
    summary = json.loads(first.read_text())
    summary["source"]["mode_source"] = "kept from the stopped build"  # shows whether the first is read again
    first.write_text(json.dumps(summary))
    # resuming with other arguments is refused by name (exit 2), and the parts stay
    assert main(["dataset", "build", str(logs), "--out", str(out), "--block-s", "3", *SPLIT[2:], "--resume"]) == 2
    resumed = build(logs, out, "--resume")
    # the first run's part was read, not rebuilt (its marked summary reached the manifest); the second rebuilt
    assert resumed.manifest["runs"][0]["mode_source"] == "kept from the stopped build"
    resumed.manifest["runs"][0]["mode_source"] = whole.manifest["runs"][0]["mode_source"]
    assert_same_dataset(whole, resumed)
