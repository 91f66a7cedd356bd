"""Shared fixtures: small hand-made worlds (fast) and cached built-in scenarios."""

from __future__ import annotations

import numpy as np
import pytest

from lab.vcan.uml_guest import host_has_vcan
from sim_bridge.terrain.heightmap import Heightmap
from sim_bridge.terrain.scenario import Scenario, StartPose
from tests.exclusive_lock import MARKER, held
from tests.shared_fixture import made_once

# The SocketCAN tier needs a kernel with vcan: inside the user-mode Linux guest tests/test_socketcan_guest.py
# boots, or on a Linux host with vcan0. Elsewhere that host test runs it in the guest.
collect_ignore = [] if host_has_vcan() else ["socketcan"]


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    """On several workers, an ``exclusive`` test runs with no other beside it but its group's (tests/exclusive_lock.py)."""
    marker = item.get_closest_marker(MARKER)
    with held(marker is not None, marker.kwargs.get("group") if marker is not None else None):
        yield


def pytest_collection_modifyitems(config, items):
    """The tests of an exclusive group first, so that the workers' first files are theirs and they run side by
    side (the rest keep their order)."""
    grouped = lambda item: (m := item.get_closest_marker(MARKER)) is not None and "group" in m.kwargs  # noqa: E731
    items[:] = [i for i in items if grouped(i)] + [i for i in items if not grouped(i)]


def plane_scenario(size_samples: int = 301, cell_m: float = 0.2, cross_slope_deg: float = 0.0,
                   yaw_rad: float = 0.0) -> Scenario:
    """A plane tilted about the x axis (rising to +y) by ``cross_slope_deg``; start at the centre facing +x."""
    y = np.arange(size_samples) * cell_m
    h = np.tile((y * np.tan(np.deg2rad(cross_slope_deg)))[:, None], (1, size_samples)).astype(np.float32)
    c = (size_samples - 1) * cell_m / 2
    return Scenario("plane", Heightmap(h, cell_m), np.zeros(h.shape, np.uint8),
                    np.array([[5.0, c], [2 * c - 5.0, c]]), StartPose(c, c, yaw_rad), 40.05, 94.6)


@pytest.fixture(scope="session")
def builtin_scenarios():
    """All six built-in scenarios at their defaults (generated once per test session)."""
    from sim_bridge.terrain.registry import SCENARIO_NAMES, make_scenario

    return {name: make_scenario(name, seed=0) for name in SCENARIO_NAMES}


@pytest.fixture(scope="session")
def manned_collection(tmp_path_factory):
    """One `offroad collect` run on `base` (200 m terrain, LiDAR 64 × 256): the simulated human drives
    160 m of route (~45 s) in MANNED mode while the controller records. Returns the --out directory."""
    from offroad.main import main

    def collect(root):
        sim = root / "sim.toml"
        sim.write_text("[terrain]\nextent_m = 200.0\n[lidar]\nazimuth_steps = 256\n")
        assert main(["collect", "--scenarios", "base", "--minutes", "0.1", "--out", str(root / "logs"),
                     "--config", str(sim), "--no-progress"]) == 0

    return made_once(tmp_path_factory, "manned_collection", collect) / "logs"


@pytest.fixture(scope="session")
def manned_dataset(manned_collection, tmp_path_factory):
    """`offroad dataset build` of ``manned_collection`` in 10 s blocks, every 3rd held out (a ~45 s run
    then has both splits). Returns its DatasetFiles."""
    from lab.dataset.dataset_files import DatasetFiles
    from offroad.main import main

    def build(root):
        assert main(["dataset", "build", str(manned_collection), "--out", str(root / "ds"), "--block-s", "10",
                     "--validation-fraction", "0.3", "--no-progress"]) == 0

    return DatasetFiles(made_once(tmp_path_factory, "manned_dataset", build) / "ds")
