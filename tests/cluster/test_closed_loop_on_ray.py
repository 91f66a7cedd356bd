"""`offroad eval closedloop --ray local`: the pool's rows, each drive's row a file of its own that --resume keeps."""

from __future__ import annotations

import csv
import json

from offroad.main import main

ARGS = ["eval", "closedloop", "--scenarios", "base", "--planners", "fixed:base,fixed:ramp", "--seconds", "3",
        "--jobs", "2", "--no-figures", "--no-progress"]


def rows(out) -> list[dict]:
    with open(out / "closedloop.csv") as f:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(f)]  # wall_s: this machine's


def test_closed_loop_drives_on_ray_local_mode_give_the_pools_rows_and_resume_keeps_written_drives(tmp_path, ray_local):
    assert main([*ARGS, "--out", str(tmp_path / "pool")]) == 0
    assert main([*ARGS, "--out", str(tmp_path / "ray"), "--ray", "local"]) == 0
    pool, ray = rows(tmp_path / "pool"), rows(tmp_path / "ray")
    assert [(r["scenario"], r["planner"]) for r in pool] == [("base", "fixed:base"), ("base", "fixed:ramp")]
    assert float(pool[0]["simulated_s"]) > 2.0  # each drive ran its 3 s (it does not reach the goal in them)
    assert pool == ray  # the tables (4 decimals)
    full = lambda out: [{k: v for k, v in json.loads(p.read_text()).items() if k != "wall_s"}  # noqa: E731
                        for p in sorted((out / "closedloop_drives").iterdir())]
    assert full(tmp_path / "pool") == full(tmp_path / "ray")  # each drive's row file: every float to its last bit
    drives = tmp_path / "pool" / "closedloop_drives"
    assert sorted(p.name for p in drives.iterdir()) == ["base__fixed_base.json", "base__fixed_ramp.json"]
    marked = json.loads((drives / "base__fixed_ramp.json").read_text()) | {"distance_m": 1234.5}
    (drives / "base__fixed_ramp.json").write_text(json.dumps(marked))
    (drives / "base__fixed_base.json").unlink()  # as if the run stopped while driving it
    assert main([*ARGS, "--out", str(tmp_path / "pool"), "--resume"]) == 0
    again = rows(tmp_path / "pool")
    assert float(again[1]["distance_m"]) == 1234.5  # the written drive kept, not driven again
    assert again[0] == pool[0]  # the missing drive driven again: the same row
