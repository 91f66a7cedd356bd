"""`python -m tests.cluster.cluster_sweep OUT SIM`: start a two-node Ray cluster on 127.0.0.1, collect the
two tiny drives into OUT through `offroad collect --ray 127.0.0.1:PORT`, stop the cluster. Run inside a
network namespace that has only the loopback device (tests/cluster/test_ray_cluster.py), Ray, which
listens on every interface, has no other address to listen on or to reach."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from tests.cluster.collections import collect
from tests.cluster.local_ray_cluster import two_node_cluster


def main(out: Path, sim: Path) -> None:
    with two_node_cluster(cpus_per_node=1) as (address, auth):
        os.environ.update(auth)  # this process is the sweep's driver: it joins with the cluster's token
        index = collect(out, sim, "--ray", address)  # 2 CPUs in all: both runs at once
    print(f"collected {len(index['runs'])} runs through {address}")


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]))
