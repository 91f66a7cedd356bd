"""The simulated vehicle: desert terrain scenarios, pybullet tracked vehicle, LiDAR / GNSS / IMU / odometry."""
