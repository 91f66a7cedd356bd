"""A real Ray cluster here: a head and a second node on 127.0.0.1 (`ray start`), a sweep through --ray
(55 s on two cores: two node starts, two 4 s drives on the cluster and the same two on the pool)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from tests.cluster.collections import TINY_SIM, assert_same_collection, collect
from tests.cluster.local_ray_cluster import ROOT

# Ray's servers listen on every interface and a driver given 127.0.0.1 is sent to the host's own address:
# in a network namespace with only the loopback device up, 127.0.0.1 is the only address there is.
LOOPBACK_ONLY = ["unshare", "--net", "--", "sh", "-c", 'ip link set lo up && exec "$0" "$@"']


def loopback_only_namespace_works() -> bool:
    try:
        return subprocess.run([*LOOPBACK_ONLY, "true"], capture_output=True, timeout=10).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


def test_a_collection_on_a_two_node_ray_cluster_is_the_pools_collection(tmp_path):
    if not loopback_only_namespace_works():
        pytest.skip("no network namespace here (unshare --net needs root): Ray would listen beyond 127.0.0.1")
    sim = tmp_path / "sim.toml"
    sim.write_text(TINY_SIM)
    run = subprocess.run([*LOOPBACK_ONLY, sys.executable, "-m", "tests.cluster.cluster_sweep",
                          str(tmp_path / "cluster"), str(sim)], env={**os.environ, "PYTHONPATH": str(ROOT)},
                         capture_output=True, text=True, timeout=400, cwd=ROOT)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-3000:]
    assert "collected 2 runs through 127.0.0.1:" in run.stdout  # 6 s asked, 4 s a run: runs 0 and 1
    on_cluster = json.loads((tmp_path / "cluster" / "collection.json").read_text())
    pool = collect(tmp_path / "pool", sim)
    assert_same_collection(pool, on_cluster)  # every message but the wall-clock fields, equal
