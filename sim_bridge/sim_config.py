"""Configuration of the simulated world: physics, drives, sensors and terrain size (TOML, validated)."""

from __future__ import annotations

from typing import Literal

import pydantic
from pydantic import Field

from foundation.config import StrictModel
from foundation.mcap.live_view import LiveConfig
from foundation.vehicle_config import VehicleConfig
from perception.map_config import MapConfig


class PhysicsConfig(StrictModel):
    timestep_s: float = Field(0.005, gt=0.0005, le=0.01, description="must divide every sensor period")
    solver_iterations: int = Field(20, ge=5, le=200)
    ground_friction: float = Field(0.8, gt=0.05, le=2.0)
    track_friction: float = Field(0.9, gt=0.05, le=2.0)
    lateral_friction_ratio: float = Field(
        0.1, gt=0.0, le=1.0,
        description="lateral / longitudinal friction of the road wheels: the skid-steer slip calibration",
    )
    side_slip_damping_per_s: float = Field(
        100.0, ge=0.0, le=150.0,
        description="lateral resistance of the tracks to side-slip of the body centre, as force / (mass · v_lat)",
    )
    side_slip_friction: float = Field(0.7, ge=0.0, le=2.0, description="cap of that resistance, × normal load")
    suspension_stiffness_npm: float = Field(60000.0, gt=1000.0, le=1e6)
    suspension_damping_nspm: float = Field(5000.0, gt=10.0, le=1e5)
    suspension_travel_m: float = Field(0.15, gt=0.01, le=0.5)


class DriveConfig(StrictModel):
    lag_s: float = Field(0.15, ge=0.0, le=2.0, description="first-order lag of each track drive")
    max_wheel_torque_nm: float = Field(2500.0, gt=10.0, le=20000.0)


class LidarConfig(StrictModel):
    """HDL-64-like: 64 beams from +2.0° to −24.8°, 1024 azimuth steps, 100 m range."""

    beams: int = Field(64, ge=1, le=128)
    azimuth_steps: int = Field(1024, ge=16, le=4096)
    upper_fov_deg: float = Field(2.0, ge=-30.0, le=45.0)
    lower_fov_deg: float = Field(-24.8, ge=-60.0, le=30.0)
    max_range_m: float = Field(100.0, gt=1.0, le=300.0)
    min_range_m: float = Field(1.0, ge=0.0, le=10.0)
    range_noise_std_m: float = Field(0.02, ge=0.0, le=1.0)
    dropout_probability: float = Field(0.01, ge=0.0, le=1.0, description="returns lost at random")
    caster: Literal["embree", "pybullet"] = Field(
        "pybullet", description="what casts the rays: pybullet's rayTestBatch (the reference, and the default until "
                                "the results are regenerated with the other), or Embree on the same terrain mesh "
                                "(≥ 7× faster, the same returns to 1 mm but on tangent rays: bench/bench_lidar.py)",
    )
    threads: int = Field(2, ge=0, le=64, description="cores the caster uses (0 = all): pybullet rayTestBatch "
                                                     "threads, or Embree processes (this one and forked helpers)")

    @pydantic.model_validator(mode="after")
    def _fov_order(self) -> "LidarConfig":
        if self.lower_fov_deg >= self.upper_fov_deg:
            raise ValueError(f"lower_fov_deg ({self.lower_fov_deg}) must be below upper_fov_deg ({self.upper_fov_deg})")
        if self.min_range_m >= self.max_range_m:  # every return would be dropped: a LiDAR that sees nothing
            raise ValueError(f"min_range_m ({self.min_range_m}) must be below max_range_m ({self.max_range_m})")
        return self


class GnssOutage(StrictModel):
    start_s: float = Field(ge=0.0)
    duration_s: float = Field(gt=0.0)


class GnssJump(StrictModel):
    """A multipath-like position jump: ``offset`` added for ``duration_s`` from ``start_s``."""

    start_s: float = Field(ge=0.0)
    duration_s: float = Field(gt=0.0)
    east_m: float = 0.0
    north_m: float = 0.0


class GnssConfig(StrictModel):
    horizontal_noise_std_m: float = Field(0.02, ge=0.0, le=50.0, description="RTK-fixed grade by default")
    vertical_noise_std_m: float = Field(0.04, ge=0.0, le=50.0)
    velocity_noise_std_mps: float = Field(0.03, ge=0.0, le=10.0)
    satellites: int = Field(14, ge=0, le=64)
    hdop: float = Field(0.8, gt=0.0, le=50.0)
    antenna_height_m: float = Field(1.6, ge=0.0, le=5.0)
    outages: list[GnssOutage] = []
    jumps: list[GnssJump] = []


class ImuConfig(StrictModel):
    """MEMS tactical-grade defaults."""

    gyro_noise_std_radps: float = Field(0.002, ge=0.0, le=1.0)
    accel_noise_std_mps2: float = Field(0.03, ge=0.0, le=10.0)
    gyro_bias_std_radps: float = Field(0.0005, ge=0.0, le=0.5, description="initial bias draw")
    accel_bias_std_mps2: float = Field(0.02, ge=0.0, le=5.0)
    gyro_bias_walk_radps_per_sqrt_s: float = Field(1e-5, ge=0.0, le=0.1)
    accel_bias_walk_mps2_per_sqrt_s: float = Field(1e-4, ge=0.0, le=1.0)


class OdometryConfig(StrictModel):
    speed_noise_std_mps: float = Field(0.01, ge=0.0, le=1.0)


class TerrainConfig(StrictModel):
    extent_m: float = Field(320.0, ge=60.0, le=2000.0)
    cell_m: float = Field(0.2, ge=0.02, le=0.2)
    tile_samples: int = Field(257, ge=3, le=362, description="mesh tile size; pybullet caps a mesh at 131,072 vertices")
    stretch_m: float | None = Field(
        None, gt=10.0, le=5000.0,
        description="drive only this many metres of the route, on the terrain around them cut from the full-size "
                    "world (sim_bridge/terrain/route_stretch.py: centred on the scenario's own terrain; the layout "
                    "stays the one the models were trained on); None: the whole route")
    stretch_margin_m: float = Field(40.0, gt=0.0, le=500.0,
                                    description="the terrain kept around a stretch, each side of its route")


class RecordingConfig(StrictModel):
    maps: bool = Field(True, description="build the perception maps from every scan and record them "
                                         "(/perception/maps, /perception/map_info)")


class SimConfig(StrictModel):
    """Root of a simulator configuration file (every section optional)."""

    seed: int = Field(0, ge=0)
    vehicle: VehicleConfig = VehicleConfig()
    physics: PhysicsConfig = PhysicsConfig()
    drive: DriveConfig = DriveConfig()
    lidar: LidarConfig = LidarConfig()
    gnss: GnssConfig = GnssConfig()
    imu: ImuConfig = ImuConfig()
    odometry: OdometryConfig = OdometryConfig()
    terrain: TerrainConfig = TerrainConfig()
    maps: MapConfig = Field(MapConfig(), description="the perception maps built from the scans: those `offroad sim` "
                                                      "records, and the onboard map builder's in `offroad demo`, "
                                                      "`collect` and `eval closedloop`")
    recording: RecordingConfig = RecordingConfig()
    live: LiveConfig = Field(LiveConfig(), description="where `offroad demo --live` and `offroad sim --live` serve "
                                                        "their log's channels (Foxglove WebSocket)")
