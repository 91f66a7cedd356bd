"""State estimation (docs/design.md §3): GNSS, INS attitude, IMU and track odometry fused by an EKF (filterpy)."""

from vehicle.estimation.attitude_sample import AttitudeSample
from vehicle.estimation.estimator_config import EstimatorConfig
from vehicle.estimation.estimator_inputs import EstimatorInputs
from vehicle.estimation.estimator_output import EstimatorOutput
from vehicle.estimation.gnss_fix import FixType, GnssFix
from vehicle.estimation.imu_sample import ImuSample
from vehicle.estimation.state_estimator import StateEstimator
from vehicle.estimation.track_speeds import TrackSpeeds

__all__ = ["AttitudeSample", "EstimatorConfig", "EstimatorInputs", "EstimatorOutput", "FixType", "GnssFix",
           "ImuSample", "StateEstimator", "TrackSpeeds"]
