"""A real Ray cluster here: a head and a second node on 127.0.0.1 (`ray start`), a sweep through --ray
(66 s on two cores: two node starts, two 4 s drives on the cluster and the same two on the pool)."""

from __future__ import annotations

from tests.cluster.collections import TINY_SIM, assert_same_collection, collect
from tests.cluster.local_ray_cluster import two_node_cluster


def test_a_collection_on_a_two_node_ray_cluster_is_the_pools_collection(tmp_path, monkeypatch):
    sim = tmp_path / "sim.toml"
    sim.write_text(TINY_SIM)
    with two_node_cluster(cpus_per_node=1) as (address, auth):
        for name, value in auth.items():
            monkeypatch.setenv(name, value)  # this process is the sweep's driver: it joins with the token
        on_cluster = collect(tmp_path / "cluster", sim, "--ray", address)  # 2 CPUs in all: both runs at once
    pool = collect(tmp_path / "pool", sim)
    assert len(on_cluster["runs"]) == 2  # 6 s asked, 4 s a run: runs 0 and 1
    assert_same_collection(pool, on_cluster)  # every message but the wall-clock fields, equal
