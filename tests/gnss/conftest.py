"""The frame and a short synthetic drive shared by the NMEA tests."""

from __future__ import annotations

import pytest

from foundation.geo.local_utm import LocalUtmFrame
from tests.estimation.synthetic_drive import ORIGIN_LAT_DEG, ORIGIN_LON_DEG, make_truth


@pytest.fixture(scope="session")
def frame() -> LocalUtmFrame:
    return LocalUtmFrame(ORIGIN_LAT_DEG, ORIGIN_LON_DEG)


@pytest.fixture(scope="session")
def truth():
    """8 s of the synthetic drive: standing 1 s, then 1.25 m/s² to 5 m/s (reached at 5 s), yaw 0.3 rad."""
    return make_truth(8.0)
