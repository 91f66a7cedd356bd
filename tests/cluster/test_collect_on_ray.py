"""`offroad collect --ray local`: the same drives as on the process pool, message by message."""

from __future__ import annotations

from tests.cluster.collections import TINY_SIM, assert_same_collection, collect


def test_a_collection_on_ray_local_mode_is_the_pools_collection(tmp_path):
    sim = tmp_path / "sim.toml"
    sim.write_text(TINY_SIM)
    pool = collect(tmp_path / "pool", sim)
    ray = collect(tmp_path / "ray", sim, "--ray", "local")
    assert [(r["run"], r["scenario"], r["terrain_seed"], r["human_seed"]) for r in pool["runs"]] == [
        (0, "base", 0, 0), (1, "ramp", 0, 1)]  # --seed 0: one terrain draw for the first pass, human seed 0 + k
    assert_same_collection(pool, ray)  # every message but the wall-clock fields, equal
