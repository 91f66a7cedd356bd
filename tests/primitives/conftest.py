"""Shared fixtures: the shipped libraries (loaded once) and one small build (solved once per session)."""

import pytest

from planning.primitives.config import PrimitiveConfig
from planning.primitives.library import PrimitiveLibrary, default_library_path

# 2 speed × 2 curvature bins × 6 behaviours = 24 problems: small enough to solve in a few seconds, and it
# holds every kind of infeasibility (no bin above, no bin left/right, shift from rest, IPOPT infeasible).
SMALL = PrimitiveConfig(
    speed_bins_mps=(0.0, 4.0),
    curvature_bins_per_m=(0.0, 0.1),
    behaviours=("keep", "accelerate", "stop", "turn_left", "turn_right", "shift_left"),
)


@pytest.fixture(scope="session")
def small_build():
    from lab.primitive_build.build import build_library

    return build_library("tracked", SMALL, workers=1, progress=False)


@pytest.fixture(scope="session", params=["tracked", "wheeled"])
def shipped(request) -> PrimitiveLibrary:
    return PrimitiveLibrary.load(default_library_path(request.param), vehicle=request.param)
