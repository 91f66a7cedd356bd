"""How far a point decoded from HDL-64 packets may lie from the simulated one it was encoded from: half of the
format's distance and rotational-position units, and float32's rounding of the decoded coordinates. Used by
tests/pointcloud/test_round_trip.py (scan -> packets -> decoder) and tests/pointcloud/test_sources.py (the UDP
and in-process sources), which bound the same decoded points."""

import math

RANGE_QUANTUM_M = 0.001  # half of the 2 mm distance unit
AZIMUTH_QUANTUM_RAD = math.radians(0.005)  # half of the 0.01° rotational-position unit
FLOAT32_SLACK_M = 1e-5  # float32 below 128 m: a step of at most 2^6 · 2^-23 = 2^-17 m ≈ 8 µm
