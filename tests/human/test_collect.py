"""`offroad collect`: MANNED logs — the human drives, the controller records and never commands."""

import itertools
import json
import shutil
from pathlib import Path

from mcap.reader import make_reader

from offroad.commands.collect import run_number, run_seeds, schedule
from offroad.main import main


def test_collect_records_a_manned_run_with_maps_and_ground_truth(manned_collection):
    out = manned_collection  # `offroad collect --scenarios base --minutes 0.1` on 200 m terrain (tests/conftest.py)
    manifest = json.loads((out / "collection.json").read_text())
    # one run is enough for 6 s: base on 200 m is 160 m of route, ~45 s
    assert len(manifest["runs"]) == 1 and manifest["runs"][0]["finished"] and manifest["seconds"] >= 6.0
    run = manifest["runs"][0]
    assert manifest["command"].startswith("offroad collect --scenarios base --minutes 0.1 --seed 0 --config ")
    assert (run["terrain_seed"], run["human_seed"]) == (0, 0)  # --seed 0, the first run
    assert abs(run["decisions"] - run["seconds"] / 0.5) <= 2  # a decision every 0.5 s
    topics, states = {}, set()
    for f in run["files"]:
        with open(f, "rb") as fh:
            reader = make_reader(fh)
            s = reader.get_summary()
            for c, n in s.statistics.channel_message_counts.items():
                topics[s.channels[c].topic] = topics.get(s.channels[c].topic, 0) + n
            for _, _, m in reader.iter_messages(topics=["/safety/state"]):
                states.add(json.loads(m.data)["state"])
    assert topics["/ground_truth/human"] == run["decisions"]
    assert {"/perception/maps", "/can/rx", "/estimator/state", "/lidar/points"} <= set(topics)
    assert topics["/perception/maps"] >= 10 * run["seconds"] - 5  # one map stack per 10 Hz revolution
    assert states == {"DISENGAGED"}  # MANNED: the controller never engaged


def test_collect_refuses_an_unknown_scenario(tmp_path, capsys):
    assert main(["collect", "--scenarios", "moon", "--minutes", "1", "--out", str(tmp_path)]) == 2
    assert "moon" in capsys.readouterr().err


def test_each_pass_over_the_scenarios_draws_new_terrain_and_each_run_a_new_human():
    # 6 scenarios, --seed 1000: runs 0-5 on terrain 1000, runs 6-11 on 1001; human seed 1000 + k
    assert [run_seeds(k, 6, 1000) for k in (0, 5, 6, 13)] == [(1000, 1000), (1000, 1005), (1001, 1006), (1002, 1013)]
    # the simulator's and the human's configured seeds add to both
    assert run_seeds(7, 6, 0, sim_seed=3, human_seed=10) == (4, 17)


def test_collect_refuses_a_negative_seed_or_no_jobs(tmp_path, capsys):
    assert main(["collect", "--minutes", "1", "--seed", "-1", "--out", str(tmp_path)]) == 2
    assert "--seed must be >= 0, got -1" in capsys.readouterr().err
    assert main(["collect", "--minutes", "1", "--jobs", "0", "--out", str(tmp_path)]) == 2
    assert "--jobs must be >= 1, got 0" in capsys.readouterr().err


def test_an_interrupted_collection_resumes_with_its_finished_runs_and_drives_the_rest_again(manned_collection,
                                                                                           tmp_path, capsys):
    out = tmp_path / "logs"
    shutil.copytree(manned_collection, out)
    sim = manned_collection.parent / "sim.toml"  # the fixture's --config
    index = json.loads((out / "collection.json").read_text())
    assert index["complete"] is True and index["max_run_time_s"] == 300.0  # the default --max-run-time
    args = ["collect", "--scenarios", "base", "--minutes", "0.1", "--out", str(out), "--config", str(sim),
            "--no-progress"]
    # the same --out again without --resume: refused, nothing touched
    assert main(args) == 2
    assert "collection.json exists: pass --resume" in capsys.readouterr().err
    # complete: nothing to resume
    assert main([*args, "--resume"]) == 0
    assert "is complete; nothing to resume" in capsys.readouterr().out
    # as an interruption leaves it: run 0 finished, run 1 in flight (a partial log, not listed)
    (out / "collection.json").write_text(json.dumps({**index, "complete": False}))
    partial = out / "collect_001_base_20261220T000000_000.mcap"
    partial.write_bytes(b"half a run")
    # other arguments than it was started with: refused, naming both
    assert main(["collect", "--scenarios", "base", "--minutes", "0.2", "--out", str(out), "--config", str(sim),
                 "--resume", "--no-progress"]) == 2
    assert "--minutes 0.1" in capsys.readouterr().err and partial.exists()
    # resumed: run 0's ~45 s already exceed the 6 s asked, so no run starts; run 1's partial log is gone
    assert main([*args, "--resume"]) == 0
    resumed = json.loads((out / "collection.json").read_text())
    assert resumed["complete"] is True and resumed["runs"] == index["runs"] and not partial.exists()
    assert "1 runs" in capsys.readouterr().out
    assert main(["collect", "--minutes", "1", "--out", str(tmp_path / "empty"), "--resume"]) == 2
    assert "no collection.json, nothing to resume" in capsys.readouterr().err


def test_a_resumed_schedule_skips_the_finished_runs_and_keeps_each_runs_number():
    # scenarios a, b in turn: runs 0 (a) and 2 (a) finished -> next 1 (b), 3 (b), 4 (a) — run k is scenario
    # k mod 2 and its seeds are run_seeds(k), so a resumed run is the drive it would have been
    assert list(itertools.islice(schedule(["a", "b"], {0, 2}), 3)) == [(1, "b"), (3, "b"), (4, "a")]
    assert run_number(Path("collect_012_rough_20261220T131704_003.mcap")) == 12
