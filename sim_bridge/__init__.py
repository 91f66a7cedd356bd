"""The simulator: desert terrain scenarios and DEM terrain, the pybullet tracked vehicle with its LiDAR / GNSS /
IMU / odometry, the simulated ECU behind the CAN interface (`offroad vehicle-sim`), HDL-64E packets over UDP, the
simulated human driver, and the `offroad sim` job with its recording. The drives that couple it to the onboard
controller are in lab/harness."""
