"""State estimation (docs/design.md §3): GNSS (and a GNSS heading), INS attitude, IMU and track odometry fused by an
EKF (filterpy)."""

from vehicle.estimation.estimator_config import EstimatorConfig
from vehicle.estimation.estimator_inputs import (
           AttitudeSample,
           EstimatorInputs,
           FixType,
           GnssFix,
           HeadingSample,
           ImuSample,
           TrackSpeeds,
)
from vehicle.estimation.estimator_output import EstimatorOutput
from vehicle.estimation.state_estimator import StateEstimator

__all__ = ["AttitudeSample", "EstimatorConfig", "EstimatorInputs", "EstimatorOutput", "FixType", "GnssFix",
           "HeadingSample", "ImuSample", "StateEstimator", "TrackSpeeds"]
