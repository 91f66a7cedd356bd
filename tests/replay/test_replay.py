"""`offroad replay`: the planner on a recorded MANNED run — fixed weights as configured, adaptive weights
learned from the network's prediction and used from the next frame on, repeatable, errors named."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from mcap.reader import make_reader

from lab.replay.recorded_run import ReplayError, read_recorded_run
from lab.replay.replay_runner import replay
from lab.training.model_file import load_model
from lab.training.result_models import result_model as shipped_model
from offroad.main import main
from planning.paper_weights import PAPER_WEIGHTS
from planning.primitives.library import PrimitiveLibrary, default_library_path

FRAMES = 40  # 4 s of map stacks: the first T fill the predictor's history, the rest have predictions


@pytest.fixture(scope="module")
def recorded(manned_collection):
    run = read_recorded_run(sorted(manned_collection.glob("*.mcap")))
    return replace(run, stacks=run.stacks[:FRAMES])


@pytest.fixture(scope="module")
def library():
    return PrimitiveLibrary.load(default_library_path("tracked"), vehicle="tracked")


def test_the_recorded_run_holds_stacks_route_and_grid(manned_collection):
    run = read_recorded_run(sorted(manned_collection.glob("*.mcap")))
    # ~45 s of driving at 10 Hz LiDAR: about 450 stacks, in time order, on the default 128 × 128 grid
    assert len(run.stacks) > 300 and np.all(np.diff([s.stamp_ns for s in run.stacks]) > 0)
    assert run.stacks[0].elevation_m.shape == (128, 128) and len(run.route_xy_m) >= 2


def test_fixed_weights_replay_plans_every_frame_with_the_scenarios_row(recorded, library):
    frames = replay(recorded, "fixed:ramp", library)
    w = np.array(PAPER_WEIGHTS["ramp"])
    assert all(f.planned for f in frames) and len(frames) == FRAMES
    np.testing.assert_allclose(frames[-1].weights, w / w.sum())
    for f in frames:
        assert 0 <= f.chosen < len(f.costs) and np.all(np.isfinite(f.costs))
        assert f.t_s[0] == 0.0 and len(f.x_m) == len(f.t_s)


def test_adaptive_replay_uses_each_solution_from_the_next_frame_and_repeats_exactly(recorded, library):
    frames = replay(recorded, "adaptive", library)
    predicted = [k for k, f in enumerate(frames) if f.distances_m is not None]
    # the streaming predictor needs T stacks (the shipped model's history): the first prediction at frame T − 1
    t = load_model(shipped_model("full"))[0].config.history_steps
    assert predicted[0] == t - 1 and len(predicted) >= FRAMES - t - 2
    solved = [k for k, f in enumerate(frames) if f.solution is not None and f.solution.ok]
    assert len(solved) >= 20
    latest = None  # the planner always plans with the latest good weights (paper §5): those after frame k − 1
    for f in frames:
        if latest is not None:
            assert f.weights == pytest.approx(latest, abs=1e-12)
        if f.solution is not None and f.solution.ok:
            latest = f.solution.weights
    last_good = frames[solved[-1]].solution
    assert sum(last_good.weights) == pytest.approx(1.0) and last_good.frames == 10
    again = replay(recorded, "adaptive", library)
    assert [f.weights for f in again] == [f.weights for f in frames]  # inline learner: the same weights


def test_replay_cli_writes_a_plan_per_frame_and_names_bad_input(manned_collection, tmp_path, capsys):
    logs = [str(p) for p in sorted(manned_collection.glob("*.mcap"))]
    out = tmp_path / "replay.mcap"
    assert main(["replay", *logs, "--planner", "fixed:base", "--out", str(out), "--max-frames", "12",
                 "--no-progress"]) == 0
    with open(out, "rb") as fh:
        plans = [json.loads(m.data) for _, _, m in make_reader(fh).iter_messages(topics=["/replay/plan"])]
    assert len(plans) == 12 and all(p["planned"] and p["planner"] == "fixed:base" for p in plans)
    assert plans[0]["chosen_costs"] == plans[0]["costs"][plans[0]["chosen"]]
    assert "12 of 12 frames planned" in capsys.readouterr().out
    assert main(["replay", *logs, "--planner", "fixed:moon", "--out", str(out)]) == 2
    assert "--planner 'fixed:moon': use 'adaptive' or 'fixed:SCENARIO' with SCENARIO one of base, ramp" in \
        capsys.readouterr().err
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file")
    assert main(["replay", str(junk), "--planner", "adaptive", "--out", str(out), "--force"]) == 2
    assert f"{junk}: not a readable MCAP log" in capsys.readouterr().err
    with open(out, "rb") as fh:  # the replay written before is kept whole
        assert sum(1 for _ in make_reader(fh).iter_messages(topics=["/replay/plan"])) == 12
    # a later file of a rotated run alone: the route was written in the first
    if len(logs) > 1:
        with pytest.raises(ReplayError, match="no /route channel .* pass all of its files"):
            read_recorded_run(logs[1:])


def test_the_recorded_future_is_the_one_the_network_is_trained_on_and_ends_with_the_track(manned_collection,
                                                                                         manned_dataset):
    from lab.evaluation.recorded_future import RecordedFuture

    future = RecordedFuture(sorted(manned_collection.glob("*.mcap")))
    s = manned_dataset.samples
    assert len(s["t0_ns"]) > 100
    for k in range(0, len(s["t0_ns"]), 37):  # every sample's 6 s future (the dataset's labels are fitted to it)
        np.testing.assert_allclose(future.step(None, int(s["t0_ns"][k])), s["future_xy"][k], atol=1e-9)
    # the run's last map stack has no 6 s of track after it: no prediction, counted
    last = read_recorded_run(sorted(manned_collection.glob("*.mcap"))).stacks[-1].stamp_ns
    assert future.step(None, last) is None and future.missing == 1
    assert future.step(None, 12345) is None and future.missing == 2  # not a map stack's stamp


def test_adaptive_replay_on_the_recorded_future_predicts_from_the_first_frame(recorded, library, tmp_path,
                                                                              manned_collection):
    frames = replay(recorded, "adaptive", library, predictor="recorded")
    # no T stacks to wait for: the first frame already has the future to learn from (the network's: frame T − 1)
    assert frames[0].distances_m is not None and all(f.distances_m is not None for f in frames if f.planned)
    net = replay(recorded, "adaptive", library)
    assert [f.chosen for f in frames][:3] == [f.chosen for f in net][:3]  # before any solve: the same weights
    assert any(a.weights != b.weights for a, b in zip(frames, net))  # then learned from another trajectory
    with pytest.raises(ValueError, match="predictor must be one of network, recorded, got 'oracle'"):
        replay(recorded, "adaptive", library, predictor="oracle")
    from lab.evaluation.replay_cache import replayed_runs

    cache = tmp_path / "cache"
    (run,) = replayed_runs(manned_collection, cache, max_frames=12, progress=False, predictor="recorded")
    assert run.predictor == "recorded" and run.predicted.all()  # 12 frames, each with the driven future
    with pytest.raises(ValueError, match="replayed with the 'recorded' predictor and the learner's 'maps' costs, asked for 'network'"):
        replayed_runs(manned_collection, cache, max_frames=12, progress=False)


def test_a_replay_whose_learner_weighs_the_true_terrains_costs_keeps_the_planners_plans(manned_collection, tmp_path):
    from lab.evaluation.replay_cache import replayed_runs

    (maps,) = replayed_runs(manned_collection, tmp_path / "maps", max_frames=12, progress=False, predictor="recorded")
    (felt,) = replayed_runs(manned_collection, tmp_path / "felt", max_frames=12, progress=False, predictor="recorded",
                            cost_source="terrain")
    assert felt.cost_source == "terrain" and maps.cost_source == "maps"
    # the plans are the planner's on its maps (the same candidates and costs), and so are the learner's frames'
    # candidates (selectable: the same rows) with their deviation and smoothness; J_h and J_r are the terrain's
    np.testing.assert_array_equal(felt.costs, maps.costs)
    np.testing.assert_array_equal(felt.learner_counts, maps.learner_counts)
    np.testing.assert_array_equal(felt.learner_costs[:, 2:], maps.learner_costs[:, 2:])
    assert np.abs(felt.learner_costs[:, :2] - maps.learner_costs[:, :2]).max() > 1e-3
    assert np.all(np.isfinite(felt.learner_costs)) and np.all(felt.learner_costs >= 0)
    with pytest.raises(ValueError, match="and the learner's 'terrain' costs, asked for 'recorded' and 'maps'"):
        replayed_runs(manned_collection, tmp_path / "felt", max_frames=12, progress=False, predictor="recorded")


def test_a_killed_or_cut_log_replays_up_to_its_last_complete_record(manned_collection, tmp_path):
    # what a kill -9 leaves: the file breaks off inside a record, possibly between a Grid and its map_info
    files = sorted(manned_collection.glob("*.mcap"))
    whole = read_recorded_run(files[:1])
    data = files[0].read_bytes()
    for fraction in (0.3, 0.6):
        cut = tmp_path / f"cut_{fraction}.mcap"
        cut.write_bytes(data[:int(len(data) * fraction)])
        part = read_recorded_run([cut])
        n = len(part.stacks)
        # the stacks before the cut, those of the whole file's beginning, stamp for stamp
        assert 0 < n < len(whole.stacks)
        assert [s.stamp_ns for s in part.stacks] == [s.stamp_ns for s in whole.stacks[:n]]
