"""The synthetic 60 s drive (generated once) and its nominal run through the estimator."""

from __future__ import annotations

import pytest

from foundation.geo.local_utm import LocalUtmFrame
from tests.estimation.synthetic_drive import (
    GAUGE_M,
    ORIGIN_LAT_DEG,
    ORIGIN_LON_DEG,
    SensorModel,
    cycle_inputs,
    make_truth,
    run,
)
from vehicle.estimation import EstimatorConfig, StateEstimator


@pytest.fixture(scope="session")
def frame() -> LocalUtmFrame:
    return LocalUtmFrame(ORIGIN_LAT_DEG, ORIGIN_LON_DEG)


@pytest.fixture(scope="session")
def truth():
    return make_truth()


def new_estimator(frame: LocalUtmFrame, **config) -> StateEstimator:
    return StateEstimator(EstimatorConfig(**config), frame, GAUGE_M)


def drive(frame, truth, **model):
    """(outputs, cycles) of the whole drive with the sensor model ``SensorModel(**model)``."""
    cycles = cycle_inputs(truth, SensorModel(**model), frame)
    return run(new_estimator(frame), cycles), cycles


@pytest.fixture(scope="session")
def nominal(frame, truth):
    return drive(frame, truth)
