"""One Ray instance on this machine for the package's local-mode tests (``--ray local``).

A sweep joins a Ray that is already initialised instead of starting its own (lab/cluster/sweep.py: it then
leaves it running), so the start and stop (~7 s on this 2-core machine) are paid once for the package, not
once per test. Ray's own start from a sweep is still exercised: tests/primitives/test_build_on_ray.py runs
after this package has shut it down, and tests/cluster/test_ray_cluster.py starts a cluster of its own."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="package")
def ray_local():
    """``ray.init`` as a sweep's ``--ray local --jobs 2`` does (2 CPUs, no dashboard); shut down after the package."""
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


@pytest.fixture
def ray_address(request):
    """A test's backend: None (the process pool) or "local" (the package's Ray instance)."""
    if request.param == "local":
        request.getfixturevalue("ray_local")
    return request.param


@pytest.fixture(scope="package")
def tiny_collection(tmp_path_factory):
    """The two 4 s drives of tests/cluster/collections.py (base, ramp; 100 m worlds), collected once per test
    run (tests/shared_fixture.py): the --out directory."""
    from tests.cluster.collections import TINY_SIM, collect
    from tests.shared_fixture import made_once

    def make(root):
        (root / "sim.toml").write_text(TINY_SIM)
        collect(root / "logs", root / "sim.toml")

    return made_once(tmp_path_factory, "cluster_tiny_collection", make) / "logs"
