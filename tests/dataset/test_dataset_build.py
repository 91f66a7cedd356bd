"""`offroad dataset build`: samples from a MANNED log — map stacks, the future in the ego frame, cluster
labels, a time-block split whose two sides share no frame, and named errors for bad logs."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from lab.dataset.dataset_config import DatasetError
from lab.dataset.dataset_files import DatasetFiles
from lab.dataset.run_logs import discover_runs
from lab.dataset.run_reader import MAP_CHANNELS, read_run
from lab.dataset.time_split import TRAIN, VALIDATION, block_split
from offroad.main import main


@pytest.fixture(scope="module")
def dataset(manned_dataset):
    return manned_dataset  # 10 s blocks, every 3rd held out (tests/conftest.py)


def test_samples_hold_T_stacks_of_the_four_maps_and_a_6_s_future_in_the_ego_frame(dataset, manned_collection):
    d, s = dataset, dataset.samples
    m = d.manifest
    assert m["channels"] == list(MAP_CHANNELS) and m["map_shape"] == [128, 128]
    # the grid's corner in the ego frame: x from −10 m, y from −32 m (perception's GridConfig), 0.5 m cells;
    # −32 + 128 · 0.5 / 2 = 0: symmetric about the ego's x axis
    assert m["map_origin_m"] == pytest.approx([-10.0, -32.0], abs=1e-6) and m["cell_m"] == 0.5
    assert d.mirror_symmetric
    assert m["samples"]["train"] + m["samples"]["validation"] == len(d) > 50
    assert m["samples"]["validation"] > 0
    stacks = d.stacks(np.arange(3))
    assert stacks.shape == (3, 5, 4, 128, 128)  # T = 5 stacks of M_h, M_r, M_f, M_u
    assert s["future_xy"].shape == (len(d), 60, 2) and s["label_xy"].shape == (len(d), 60, 2)
    # The stacks are the recorded maps: sample k's newest stack is frame `frame[k]` of its run's log.
    run = discover_runs([manned_collection])[0]
    rec = read_run(run.files)
    k = len(d) // 2
    np.testing.assert_allclose(d.stacks([k])[0, -1], rec.frames[s["frame"][k]], atol=2e-3 * np.abs(rec.frames).max())
    # The future, taken back to the world frame with the pose of the newest stack, is the estimator's track
    # 0.1 … 6.0 s later (linear interpolation of the 100 Hz track).
    x0, y0, yaw = rec.frame_pose[s["frame"][k]]
    f = s["future_xy"][k].astype(np.float64)
    world = np.stack([x0 + np.cos(yaw) * f[:, 0] - np.sin(yaw) * f[:, 1],
                      y0 + np.sin(yaw) * f[:, 0] + np.cos(yaw) * f[:, 1]], axis=1)
    times = s["t0_ns"][k] + np.arange(1, 61) * 100_000_000
    expect = np.stack([np.interp(times, rec.track_stamp_ns, rec.track[:, j]) for j in (0, 1)], axis=1)
    np.testing.assert_allclose(world, expect, atol=1e-4)  # float32 storage of metres
    # Ego frame: driving forward along the route, the future runs along +x (6 s at 2–5 m/s: 10–30 m ahead)
    moving = s["speed_mps"] > 1.0
    assert moving.sum() > 20
    assert np.all(s["future_xy"][moving, -1, 0] > 5.0)
    assert np.median(np.abs(s["future_xy"][moving, -1, 1])) < 2.0  # the human stays near the straight route


def test_labels_are_the_closest_cluster_trajectory_and_their_fit_error_is_kept(dataset):
    s = dataset.samples
    err = np.linalg.norm(s["label_xy"] - s["future_xy"], axis=2).mean(axis=1)
    np.testing.assert_allclose(s["label_fit_m"], err, atol=1e-4)  # mean L2 over the 60 points (eq. 8's metric)
    # straight driving on base: the library's keep / accelerate chains fit the person's path to a few dm
    assert np.median(s["label_fit_m"]) < 0.6
    assert dataset.manifest["label_fit_m"]["p50"] == pytest.approx(float(np.median(s["label_fit_m"])), rel=1e-5)


def test_train_and_validation_spans_never_share_a_frame(dataset):
    s, cfg = dataset.samples, dataset.config
    past = max(cfg.history_steps - 1, cfg.ego_history_steps - 1) * 0.1e9
    span = np.stack([s["t0_ns"] - past, s["t0_ns"] + 6.0e9], axis=1)
    train, val = s["split"] == TRAIN, s["split"] == VALIDATION
    for a in span[val]:
        overlaps = (span[train, 0] <= a[1]) & (span[train, 1] >= a[0])
        assert not overlaps.any()
    assert dataset.manifest["dropped"]["spanning_into_the_other_split"] > 0


def test_block_split_by_hand():
    # One run, blocks of 10 s, every 2nd block held out (fraction 0.5; seed 0 draws offset 1: blocks 1, 3 …),
    # spans of 1 s past + 2 s future.
    t0 = np.array([1.5, 5.0, 9.5, 12.0, 15.0, 19.5, 25.0]) * 1e9
    split, block = block_split(t0.astype(np.int64), np.zeros(7, np.int64), np.zeros(1, np.int64), int(1e9), int(2e9),
                               10.0, 0.5, seed=0)
    assert block.tolist() == [0, 0, 0, 1, 1, 1, 2]
    offset = int(np.random.default_rng(0).integers(2))
    train_block, val_block = (1, 0) if offset == 0 else (0, 1)
    assert split[0] == (VALIDATION if val_block == 0 else TRAIN)  # 0.5–3.5 s: inside block 0
    # 9.5 s: its future reaches 11.5 s (block 1, the other split) -> dropped; so is 12 s (past 11 s is in 1
    # but fine) only if its past reaches block 0: 11 s is not -> kept
    assert split[2] == -1 and split[3] != -1
    assert split[5] == -1  # 19.5 s: future to 21.5 s in block 2, the other split


def test_the_split_per_scenario_holds_out_blocks_of_every_scenario():
    # Four one-block runs alternating two scenarios (0, 1, 0, 1), one sample each at 5 s of a 10 s block,
    # every 2nd block held out (fraction 0.5). Counted over the collection, the held-out blocks are every
    # other run — all of one scenario (the aliasing of a collection-wide split); counted per scenario, each of
    # the two scenarios holds out one of its two blocks.
    t0 = np.full(4, 5e9).astype(np.int64)
    runs = np.arange(4)
    starts = np.zeros(4, np.int64)
    whole, _ = block_split(t0, runs, starts, int(1e9), int(2e9), 10.0, 0.5, seed=0)
    scenario = np.array([0, 1, 0, 1])
    held_whole = {int(g) for g in scenario[whole == VALIDATION]}
    assert len(held_whole) == 1  # blocks 0, 2 or 1, 3: one scenario
    per, _ = block_split(t0, runs, starts, int(1e9), int(2e9), 10.0, 0.5, seed=0, run_group=scenario)
    assert [int(np.sum((per == VALIDATION) & (scenario == g))) for g in (0, 1)] == [1, 1]
    # one group is the collection split exactly (the same offset draw): a random collection of 9 runs
    rng = np.random.default_rng(3)
    run_index = np.sort(rng.integers(0, 9, 400))
    t0 = rng.integers(0, int(200e9), 400)
    a = block_split(t0, run_index, np.zeros(9, np.int64), int(1e9), int(6e9), 30.0, 0.1, seed=5)
    b = block_split(t0, run_index, np.zeros(9, np.int64), int(1e9), int(6e9), 30.0, 0.1, seed=5,
                    run_group=np.zeros(9, np.int64))
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    with pytest.raises(ValueError, match="one entry per run"):
        block_split(t0, run_index, np.zeros(9, np.int64), int(1e9), int(6e9), 30.0, 0.1, seed=5,
                    run_group=np.zeros(3, np.int64))


def test_bad_logs_are_refused_naming_the_file_and_channel(manned_collection, tmp_path):
    with pytest.raises(DatasetError, match="no such file or directory"):
        discover_runs([tmp_path / "nothing"])
    junk = tmp_path / "junk_000.mcap"
    junk.write_bytes(b"not an mcap file at all")
    with pytest.raises(DatasetError, match=r"junk_000\.mcap: not a readable MCAP log"):
        read_run([junk])
    # A log cut in half (a kill, a disk that filled, a copy that stopped): read up to its last complete record —
    # the frames of the first half, the same as the whole file's first ones
    run = discover_runs([manned_collection])[0]
    cut = tmp_path / "cut_000.mcap"
    data = run.files[0].read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    whole, part = read_run([run.files[0]]), read_run([cut])
    n = len(part.frame_stamp_ns)
    assert 0 < n < len(whole.frame_stamp_ns) and np.array_equal(part.frame_stamp_ns, whole.frame_stamp_ns[:n])
    # A log without the maps: an MCAP of the estimator alone.
    from vehicle.logging.runtime_log import RuntimeLog

    log = RuntimeLog(tmp_path / "est", fsync=False, prefix="est")
    log.write_json("/estimator/state", "offroad.EstimatorState", {"type": "object"}, {"stamp_ns": 1}, 1)
    log.close()
    [path] = sorted((tmp_path / "est").glob("*.mcap"))
    with pytest.raises(DatasetError, match=r"no channel /perception/maps, /perception/map_info"):
        read_run([path])
    # The CLI turns it into exit status 2 and the message.
    assert main(["dataset", "build", str(path), "--out", str(tmp_path / "ds"), "--no-progress"]) == 2


def test_a_split_that_leaves_one_side_empty_is_refused(manned_collection, tmp_path, capsys):
    # One ~45 s run in 100 s blocks is a single block: it would all be validation, nothing to train on.
    assert main(["dataset", "build", str(manned_collection), "--out", str(tmp_path / "ds"), "--block-s", "100",
                 "--no-progress"]) == 2
    assert "no training sample: 1 block(s) of 100 s in 1 run(s)" in capsys.readouterr().err


def test_a_held_out_dataset_is_all_validation(manned_collection, dataset, tmp_path):
    # a test set from a fresh collection: every sample validation, none dropped at split edges
    out = tmp_path / "held"
    assert main(["dataset", "build", str(manned_collection), "--out", str(out), "--held-out", "--no-progress"]) == 0
    held = DatasetFiles(out)
    assert held.manifest["samples"] == {"train": 0, "validation": len(held)}
    assert held.manifest["dropped"]["spanning_into_the_other_split"] == 0
    # the same samples as the split build plus those it dropped at the split's edges
    assert len(held) == len(dataset) + dataset.manifest["dropped"]["spanning_into_the_other_split"]
    # a manifest from before split_by says how it was split: over the whole collection
    assert dataset.config.split_by == "scenario"  # the default build
    manifest = json.loads((out / "manifest.json").read_text())
    del manifest["config"]["split_by"]
    (out / "manifest.json").write_text(json.dumps(manifest))
    assert DatasetFiles(out).config.split_by == "collection"


def test_samples_whose_future_stands_are_dropped_and_counted(manned_collection, tmp_path):
    # The run starts from a stand and brakes onto its goal, so some 6 s futures stay short; nothing in it
    # stands still mid-route, so the default 1 m drops none of them.
    def build(name, metres):
        rc = main(["dataset", "build", str(manned_collection), "--out", str(tmp_path / name), "--held-out",
                   "--min-future-distance", str(metres), "--no-progress"])
        return rc, tmp_path / name

    rc, out = build("all", 0)
    assert rc == 0
    every = DatasetFiles(out)
    reach = np.hypot(every.samples["future_xy"][..., 0], every.samples["future_xy"][..., 1]).max(axis=1)
    assert every.manifest["dropped"]["standing"] == 0
    rc, out = build("default", 1.0)
    assert rc == 0 and len(DatasetFiles(out)) == len(every)  # no future within 1 m: none dropped
    short = int(np.count_nonzero(reach < 20.0))
    assert 0 < short < len(every)  # the start and the braking (≤ 20 m in 6 s) — the cruise reaches 20–30 m
    rc, out = build("20m", 20.0)
    assert rc == 0
    strict = DatasetFiles(out)
    assert strict.manifest["dropped"]["standing"] == short and len(strict) == len(every) - short
    assert reach[reach >= 20.0].min() == pytest.approx(  # exactly the far-reaching ones are kept
        np.hypot(strict.samples["future_xy"][..., 0], strict.samples["future_xy"][..., 1]).max(axis=1).min(), abs=1e-5)


def test_a_dataset_with_missing_frames_is_refused_by_name(dataset, tmp_path):
    copy = tmp_path / "ds"
    shutil.copytree(dataset.root, copy)
    for f in (copy / "frames").glob("*.npy"):
        f.unlink()
    with pytest.raises(DatasetError, match="the frames of run .* are missing"):
        DatasetFiles(copy)
    (copy / "manifest.json").write_text(json.dumps({"format": "something else"}))
    with pytest.raises(DatasetError, match="format 'something else'"):
        DatasetFiles(copy)


def test_two_runs_of_one_name_are_refused(manned_collection, tmp_path, capsys):
    # the same collection copied elsewhere: its run names repeat, so their frames would overwrite
    copy = tmp_path / "copy"
    copy.mkdir()
    for f in manned_collection.glob("*.mcap"):
        shutil.copy(f, copy / f.name)
    assert main(["dataset", "build", str(manned_collection), str(copy), "--out", str(tmp_path / "ds"),
                 "--no-progress"]) == 2
    assert "runs named alike in different places: collect_000_base" in capsys.readouterr().err
