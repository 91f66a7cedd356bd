"""The weight experiments: one adaptive replay stands for every planner (a fixed row's choice is
argmin(J·ŵ + offset) on the frame's candidates), the selection counts with their arithmetic, and
`offroad eval all` end to end on the test collection (reduced: its first frames)."""

from __future__ import annotations

import csv
from dataclasses import replace

import numpy as np
import pytest

from lab.evaluation.replay_cache import ReplayedRun
from lab.evaluation.weight_experiments import PAPER_COMPARED, learned_weights, recovery, selection
from lab.replay.recorded_run import read_recorded_run
from lab.replay.replay_runner import replay
from offroad.main import main
from planning.paper_weights import PAPER_WEIGHTS
from planning.primitives.library import PrimitiveLibrary, default_library_path
from tests.evaluation.hand_made_runs import hand_made_run


def test_selection_counts_optimal_joint_and_non_optimal_frames():
    # base: key metric = mean deviation. Two candidates per frame: A cheap in J_Γ (every fixed row but
    # ramp's — deviation weight 0.007 — picks the one cheaper in the other costs), B cheap in J_h.
    a = [0.0, 0.0, 0.1, 0.0]  # on the route …
    b = [0.0, 0.0, 0.9, 0.0]  # … off it: every row prefers A (costs equal elsewhere)
    frames = [np.array([a, b])] * 4
    offsets = [np.array([0.5, 2.0])] * 4  # metres from the route
    # frame 0: the first solve (not counted); frames 1, 2: adaptive chose A as all others → joint optimal;
    # frame 3: adaptive chose B (2.0 m) while the others chose A (0.5 m) → non-optimal
    rows, _ = selection([hand_made_run("base", frames, [0, 0, 0, 1], offsets)])
    base = next(r for r in rows if r["scenario"] == "base")
    assert base["compared"] == "ramp"  # the paper's Straight table: Base against Ramp
    assert (base["frames"], base["optimal"], base["joint_optimal"], base["non_optimal"]) == (3, 0, 2, 1)
    assert base["ours_is_optimal_pct"] == pytest.approx(200 / 3)  # 2 of 3 frames
    assert (base["optimal_all"], base["joint_optimal_all"], base["non_optimal_all"]) == (0, 2, 1)
    # strictly better than every other row: C costs more than A in J_Γ and J_s, so every row picks A
    # (0.5 m off the route); adaptive picks C, 0.2 m off → optimal
    c = [0.0, 0.0, 0.2, 0.5]
    rows, _ = selection([hand_made_run("base", [np.array([a, c])] * 2, [0, 1], [np.array([0.5, 0.2])] * 2)])
    base = next(r for r in rows if r["scenario"] == "base")
    assert (base["frames"], base["optimal"], base["optimal_all"]) == (1, 1, 1)


def test_selection_against_the_papers_rows_and_against_every_other_row_differ_where_a_sibling_row_wins():
    # cross: key metric = roughness (J_r × 0.01 m²). Candidate R is the least rough but dear in J_Γ;
    # candidate S is on the route. Base's row (w_r 0.377 vs w_Γ 0.167): f_R = (0.377·0.2 + 0.167·1.0)/0.9998
    # = 0.242, f_S = (0.377·0.5 + 0.167·0.1)/0.9998 = 0.205 → S. Rough's row (w_r 0.797, w_Γ 0.012):
    # f_R = 0.797·0.2 + 0.012·1.0 = 0.171, f_S = 0.797·0.5 + 0.012·0.1 = 0.400 → R.
    r_cand = [0.0, 0.2, 1.0, 0.0]
    s_cand = [0.0, 0.5, 0.1, 0.0]
    frames = [np.array([r_cand, s_cand])] * 3
    # adaptive picks S: as good as the paper's compared row (base: S) → joint optimal; but rough's row
    # picks R (J_r 0.2 < 0.5) → against every other row non-optimal
    rows, _ = selection([hand_made_run("cross", frames, [1, 1, 1], [np.zeros(2)] * 3)])
    cross = next(r for r in rows if r["scenario"] == "cross")
    assert cross["compared"] == "base"  # the paper's Cross table: Base against Cross
    assert (cross["frames"], cross["joint_optimal"], cross["non_optimal"]) == (2, 2, 0)
    assert (cross["joint_optimal_all"], cross["non_optimal_all"]) == (0, 2)
    assert cross["ours_is_optimal_pct"] == pytest.approx(100.0) and cross["ours_is_optimal_pct_all"] == pytest.approx(0.0)
    with pytest.raises(ValueError, match=r"selection of base: compared rows \['base'\] are not other scenarios"):
        selection([], compared={**PAPER_COMPARED, "base": ("base",)})


def test_selection_grades_the_humans_hidden_weights_on_the_same_candidates():
    # cross again (key metric roughness), R least rough but dear in J_Γ, S on the route: base's row picks S
    # (f_S 0.205 < f_R 0.242, arithmetic above). Hidden weights (0.1, 0.8, 0.05, 0.05): f_R = 0.8·0.2 + 0.05·1.0
    # = 0.210, f_S = 0.8·0.5 + 0.05·0.1 = 0.405 → R, J_r 0.2 < S's 0.5 → optimal, strictly, in both frames.
    r_cand, s_cand = [0.0, 0.2, 1.0, 0.0], [0.0, 0.5, 0.1, 0.0]
    frames = [np.array([r_cand, s_cand])] * 3
    rows, _ = selection([hand_made_run("cross", frames, [1, 1, 1], [np.zeros(2)] * 3, hidden=(0.1, 0.8, 0.05, 0.05))])
    cross = next(r for r in rows if r["scenario"] == "cross")
    assert cross["hidden_frames"] == 2 and cross["hidden_is_optimal_pct"] == pytest.approx(100.0)
    # against every other row too: rough's row picks R as well (J_r 0.2 = 0.2) → joint optimal, 100 %
    assert cross["hidden_is_optimal_pct_all"] == pytest.approx(100.0)
    # hidden weights all on J_Γ (0, 0, 1, 0): f_S 0.1 < f_R 1.0 → S, J_r 0.5 — as base's S: joint (100 %),
    # and worse than rough's R (0.2) → non-optimal against every other row (0 %)
    rows, _ = selection([hand_made_run("cross", frames, [1, 1, 1], [np.zeros(2)] * 3, hidden=(0.0, 0.0, 1.0, 0.0))])
    cross = next(r for r in rows if r["scenario"] == "cross")
    assert cross["hidden_is_optimal_pct"] == pytest.approx(100.0) and cross["hidden_is_optimal_pct_all"] == pytest.approx(0.0)
    # frames before the human's first decision (hidden NaN) are not graded: no frame, no percentage
    rows, _ = selection([hand_made_run("cross", frames, [1, 1, 1], [np.zeros(2)] * 3, hidden=(np.nan,) * 4)])
    cross = next(r for r in rows if r["scenario"] == "cross")
    assert cross["frames"] == 2 and cross["hidden_frames"] == 0 and cross["hidden_is_optimal_pct"] is None


def test_learned_and_recovered_weights_are_means_over_the_evaluated_frames():
    run = hand_made_run("rough", [np.array([[0, 0, 0, 0], [1, 1, 1, 1.0]])] * 3, [0, 0, 0], [np.zeros(2)] * 3)
    w = next(r for r in learned_weights([run]) if r["scenario"] == "rough")
    assert w["frames"] == 2 and w["w_r"] == pytest.approx(0.6) and w["largest"] == "w_r"
    assert w["paper_largest"] == "w_r"  # the paper's rough row: 0.797
    rec = next(r for r in recovery([run]) if r["scenario"] == "rough")
    # cos((0.1, 0.6, 0.2, 0.1), (0.2, 0.5, 0.2, 0.1)) = 0.37 / (√0.42 · √0.34) = 0.979
    assert rec["cosine"] == pytest.approx(0.37 / (np.sqrt(0.42) * np.sqrt(0.34)))
    assert rec["argmax_agrees"] and rec["largest_hidden"] == "w_r"
    # equal weights against the same hidden means: cos((1, 1, 1, 1), (0.2, 0.5, 0.2, 0.1)) = 1.0 / (2 · √0.34) = 0.857
    assert rec["uniform_cosine"] == pytest.approx(1.0 / (2 * np.sqrt(0.34)))


def test_recovery_says_when_the_learner_is_no_better_than_equal_weights():
    # 131 frames: frame 0 is the first solve, 130 are evaluated, in 3 blocks of ≤ 60 (60, 60, 10)
    frames = [np.array([[0, 0, 0, 0], [1, 1, 1, 1.0]])] * 131
    hidden = (0.2, 0.5, 0.2, 0.1)
    # the learner at the hidden weights on every frame: cosine 1 against equal weights' 1 / (2 · √0.34) = 0.857,
    # the same +0.143 on every frame, so every block's mean is it and so is the interval
    exact = next(r for r in recovery([hand_made_run("rough", frames, [0] * 131, [np.zeros(2)] * 131, hidden=hidden,
                                                    used=hidden)]) if r["scenario"] == "rough")
    gain = 1.0 - 1.0 / (2 * np.sqrt(0.34))
    assert exact["frames"] == 130 and exact["equal_frame_cosine"] == pytest.approx(1.0 / (2 * np.sqrt(0.34)))
    assert (exact["versus_equal"], exact["versus_equal_low"], exact["versus_equal_high"]) == pytest.approx((gain,) * 3)
    assert exact["against_equal_weights"] == "better"
    # a learner that stays at equal weights: difference 0 on every frame, the interval [0, 0] holds 0 -> no better
    flat = next(r for r in recovery([hand_made_run("rough", frames, [0] * 131, [np.zeros(2)] * 131, hidden=hidden,
                                                   used=(0.25,) * 4)]) if r["scenario"] == "rough")
    assert flat["versus_equal"] == pytest.approx(0.0) and flat["against_equal_weights"] == "no better"
    # farther from the hidden weights than equal weights: cos((1, 0, 0, 0), hidden) = 0.2 / √0.34 = 0.343 < 0.857
    off = next(r for r in recovery([hand_made_run("rough", frames, [0] * 131, [np.zeros(2)] * 131, hidden=hidden,
                                                  used=(1.0, 0.0, 0.0, 0.0))]) if r["scenario"] == "rough")
    assert off["versus_equal"] == pytest.approx(0.2 / np.sqrt(0.34) - 1.0 / (2 * np.sqrt(0.34)))
    assert off["against_equal_weights"] == "worse"
    # two frames are one block: no interval, said so
    short = next(r for r in recovery([hand_made_run("rough", frames[:3], [0] * 3, [np.zeros(2)] * 3, hidden=hidden,
                                                    used=hidden)]) if r["scenario"] == "rough")
    assert short["against_equal_weights"] == "no interval (one block of frames)"


def test_a_fixed_rows_choice_is_the_argmin_over_one_replays_candidates(manned_collection):
    lib = PrimitiveLibrary.load(default_library_path("tracked"), vehicle="tracked")
    run = read_recorded_run(sorted(manned_collection.glob("*.mcap")))
    run = replace(run, stacks=run.stacks[:25])
    for row in ("ramp", "long_curve"):
        w = np.asarray(PAPER_WEIGHTS[row])
        for f in replay(run, f"fixed:{row}", lib):
            assert int(np.argmin(f.costs @ (w / w.sum()) + f.offsets)) == f.chosen


def test_relearning_from_the_replays_frames_gives_the_replays_weights_and_choices(manned_collection):
    from lab.evaluation.replay_cache import collection_runs, relearn, replay_run

    lib = PrimitiveLibrary.load(default_library_path("tracked"), vehicle="tracked")
    run = replay_run(collection_runs(manned_collection)[0], lib, max_frames=40)
    again = relearn(run)
    np.testing.assert_allclose(again.weights_used, run.weights_used, atol=1e-12)
    np.testing.assert_array_equal(again.chosen, run.chosen)
    np.testing.assert_array_equal(again.solved, run.solved)
    assert run.solved.sum() >= 20  # 40 frames, the first T without a prediction
    # the learner weighed the selectable candidates (WeightConfig's default): its frames are the plans'
    assert run.learner_set == "selectable"
    framed = run.learner_counts > 0
    np.testing.assert_array_equal(run.learner_counts[framed], run.counts[framed])
    from planning.weights.weight_config import WeightConfig

    with pytest.raises(ValueError, match="replayed with the learner's candidate set 'selectable'.*'drivable:128'"):
        relearn(run, WeightConfig(candidate_set="drivable"))


def test_a_replay_with_the_drivable_learner_weighs_more_than_the_selectable_candidates(manned_collection):
    from planning.weights.weight_config import WeightConfig

    lib = PrimitiveLibrary.load(default_library_path("tracked"), vehicle="tracked")
    run = read_recorded_run(sorted(manned_collection.glob("*.mcap")))
    run = replace(run, stacks=run.stacks[:30])
    frames = replay(run, "adaptive", lib, learner_config=WeightConfig(candidate_set="drivable", drivable_sample=64))
    framed = [f for f in frames if f.learner_costs is not None]
    assert len(framed) >= 15  # 30 stacks, the first T without a prediction
    # every frame: the selectable candidates (their distances kept for the experiments) + up to 64 more
    assert all(len(f.costs) <= len(f.learner_costs) <= len(f.costs) + 64 for f in framed)
    assert sum(len(f.learner_costs) - len(f.costs) for f in framed) > 0
    assert all(f.distances_m is not None and len(f.distances_m) == len(f.costs) for f in framed)


def test_eval_all_end_to_end_on_the_test_collection(manned_collection, tmp_path, capsys):
    out = tmp_path / "results"
    sim = tmp_path / "sim.toml"
    sim.write_text("[terrain]\nextent_m = 100.0\n[lidar]\nazimuth_steps = 256\n")
    assert main(["eval", "all", "--logs", str(manned_collection), "--out", str(out), "--max-frames", "40",
                 "--timing-seconds", "4", "--sim-config", str(sim), "--closedloop-scenarios", "base",
                 "--closedloop-planners", "adaptive,fixed:rough,human", "--closedloop-seconds", "5",
                 "--closedloop-sim-config", str(sim), "--jobs", "2", "--no-progress"]) == 0
    for name in ("weights.csv", "recovery.csv", "refusals.csv", "selection.csv", "candidates_base.csv", "RESULTS.md",
                 "weights.png",
                 "selection_base.png", "timing.csv", "closedloop.csv", "closedloop.md", "closedloop.png"):
        assert (out / name).exists(), name
    closed = list(csv.DictReader((out / "closedloop.csv").read_text().splitlines()))
    # three drives of base, 5 s each, on the first terrain draw: too short for the ~60 m route, so none
    # reaches the goal; the simulated human drove the third
    assert [(r["scenario"], r["planner"], r["draw"], r["goal_reached"]) for r in closed] == [
        ("base", "adaptive", "0", "False"), ("base", "fixed:rough", "0", "False"), ("base", "human", "0", "False")]
    assert all(float(r["simulated_s"]) == pytest.approx(5.0, abs=0.011) for r in closed)  # 500 cycles of 10 ms
    timing = {r.split(",")[0]: r.split(",") for r in (out / "timing.csv").read_text().splitlines()[1:]}
    # 4 s of control at 100 Hz: 400 cycles, 40 of them planning; the network ticks once per map stack
    assert int(timing["control cycle (no plan)"][1]) + int(timing["planning cycle (maps → command)"][1]) == 400
    assert int(timing["planning cycle (maps → command)"][1]) == 40 and int(timing["network"][1]) >= 30
    text = (out / "RESULTS.md").read_text()
    assert "## Selection statistics (paper §5.3.4)" in text and "![weights.png](weights.png)" in text
    assert "## The learner's refused solves" in text and "| base | " in text.split("## The learner's refused solves")[1]
    assert "## Closed loop (beyond the paper" in text and "![closedloop.png](closedloop.png)" in text
    assert "--closedloop-scenarios base --closedloop-planners adaptive,fixed:rough,human --closedloop-seconds 5" in text
    # both controller drives measured against the human's: a path distance in metres, finite
    likeness = [line for line in text.splitlines() if line.startswith("| fixed:rough | 1 | ")]
    assert likeness and float(likeness[0].split("|")[3]) >= 0.0, likeness
    assert "human-likeness base: path: adaptive " in text
    from importlib.metadata import version

    # the page says what it ran on: the drives follow the libraries' last bits (library_versions.py)
    assert f"Measured with numpy {version('numpy')}, scipy {version('scipy')}, pybullet {version('pybullet')}" in text
    rows = {r.split(",")[0]: r for r in (out / "selection.csv").read_text().splitlines()[1:]}
    frames = int(next(r for r in csv.DictReader((out / "selection.csv").read_text().splitlines())
                      if r["scenario"] == "base")["frames"])
    assert 0 < frames < 40  # after the predictor's T stacks and the first solve
    # the objectives table re-learns the same frames with each objective: its row of the onboard one (the
    # likelihood) is the selection table's, and the human's row is the selection table's hidden weights'
    objectives = list(csv.DictReader((out / "objectives.csv").read_text().splitlines()))
    paper = "expected distance (eq. 18, the paper's)"
    pooled = ", solved once per human terrain class (what the frames reveal)"
    assert [(r["objective"], r["measure"][:9]) for r in objectives] == [
        (paper, "selection"), (paper, "recovery "), ("likelihood", "selection"), ("likelihood", "recovery "),
        (paper + pooled, "selection"), (paper + pooled, "recovery "), ("likelihood" + pooled, "selection"),
        ("likelihood" + pooled, "recovery "), ("the human's hidden weights", "selection")]
    base_row = next(r for r in csv.DictReader((out / "selection.csv").read_text().splitlines())
                    if r["scenario"] == "base")
    assert float(objectives[2]["base"]) == pytest.approx(float(base_row["ours_is_optimal_pct"]), abs=1e-4)
    assert float(objectives[8]["base"]) == pytest.approx(float(base_row["hidden_is_optimal_pct"]), abs=1e-4)
    # 'pooled': the learner's objective solved once per human terrain class on the cached frames (pooled_bound.py),
    # the same in the selection table, its objectives row and recomputed here from the cache
    from lab.evaluation.pooled_bound import pooled_run
    from lab.evaluation.replay_cache import relearn

    cached_runs = [relearn(ReplayedRun.load(p)) for p in sorted((out / "replays").glob("*.npz"))]
    pooled_rows, _ = selection([pooled_run(r)[0] for r in cached_runs])
    base_pooled = next(r for r in pooled_rows if r["scenario"] == "base")["ours_is_optimal_pct"]
    assert float(base_row["pooled_is_optimal_pct"]) == pytest.approx(base_pooled, abs=1e-4)
    assert float(objectives[6]["base"]) == pytest.approx(base_pooled, abs=1e-4)  # the likelihood's pooled row
    recovered = next(csv.DictReader((out / "recovery.csv").read_text().splitlines()))
    assert 0.5 <= float(recovered["pooled_cosine"]) <= 1.0  # two positive weight vectors: cosine ≥ 0.5
    assert "## The learner's objective (beyond the paper" in text
    printed = capsys.readouterr().out
    assert "selection base: optimal + joint optimal" in printed
    assert "closed loop base: adaptive did NOT reach the goal (0 of 1 fixed rows did)" in printed
    # the replays are cached: a second command reuses them
    cached = sorted(p.name for p in (out / "replays").glob("*.npz"))
    assert cached and all(name.endswith("_first40.npz") for name in cached)
    assert main(["eval", "selection", "--logs", str(manned_collection), "--out", str(out), "--max-frames", "40",
                 "--no-progress", "--no-figures"]) == 2  # into a non-empty --out: refused, nothing run
    assert "exists and is not empty: pass --force" in capsys.readouterr().err
    assert main(["eval", "selection", "--logs", str(manned_collection), "--out", str(out), "--max-frames", "40",
                 "--no-progress", "--no-figures", "--force"]) == 0
    assert (out / "selection.csv").read_text().splitlines()[1:] == [rows[k] for k in rows]
    assert main(["eval", "weights", "--logs", str(tmp_path), "--out", str(out), "--force"]) == 2
    assert f"{tmp_path}: no collection.json" in capsys.readouterr().err
