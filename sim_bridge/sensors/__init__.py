"""Simulated sensors: LiDAR (pybullet rayTestBatch, or Embree on the same terrain mesh), GNSS, IMU and track odometry.

Each sensor sees the world only through the ground truth it is handed and its own seeded noise;
what it returns is what the vehicle "measures". Ground truth is never mixed in.
"""
