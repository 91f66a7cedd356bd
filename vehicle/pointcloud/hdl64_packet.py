"""The Velodyne HDL-64E (S2/S3, single return) UDP data packet: layout, constants, angle conversion.

One place for the wire format, shared by the simulator's encoder and the onboard decoder
(docs/lidar_packets.md has the byte table and the sources). All multi-byte fields are little-endian.

    offset  size  field
    0       1200  12 firing blocks of 100 bytes:
                    +0  uint16 block id: 0xEEFF = upper block (lasers 0–31), 0xDDFF = lower (32–63)
                        (bytes FF EE / FF DD on the wire)
                    +2  uint16 rotational position, 0.01° units, 0 ≤ value < 36000
                    +4  32 × (uint16 distance in 2 mm units, 0 = no return; uint8 intensity)
    1200    4     uint32 time stamp, µs since the top of the hour (0 ≤ value < 3.6e9)
    1204    2     status type, status value (HDL-64E S2/S3; "factory bytes" on the HDL-32E/VLP-16)

Upper and lower blocks alternate (upper, lower, upper, ...), so one packet holds 6 firings
("columns") of all 64 lasers; both blocks of a firing carry the same rotational position.

Angles. Velodyne's rotational position α is measured clockwise (seen from above) from the sensor's
+y axis, which points forward; the sensor frame is x right, y forward, z up. Ours (REP-103) is
x forward, y left, z up with azimuth φ counter-clockwise from +x. Then x_ours = y_vel, y_ours = −x_vel
(as velodyne_pointcloud's rawdata.cc does) and φ = −α (mod 360°): α = (36000 − φ_centideg) mod 36000.
A real HDL-64E spins so that α increases with time; our azimuth therefore decreases with time.
"""

from __future__ import annotations

import math
import struct

import numpy as np

PACKET_SIZE = 1206
BLOCKS_PER_PACKET = 12
BLOCK_SIZE = 100
LASERS_PER_BLOCK = 32
LASERS = 64
FIRINGS_PER_PACKET = BLOCKS_PER_PACKET // 2  # an upper + a lower block make one firing of all 64 lasers
UPPER_BLOCK_ID = 0xEEFF
LOWER_BLOCK_ID = 0xDDFF
TIMESTAMP_OFFSET = BLOCKS_PER_PACKET * BLOCK_SIZE  # 1200
DEFAULT_PORT = 2368

DISTANCE_UNIT_M = 0.002
MAX_DISTANCE_UNITS = 0xFFFF  # 131.07 m
MAX_DISTANCE_M = MAX_DISTANCE_UNITS * DISTANCE_UNIT_M
AZIMUTH_UNITS_PER_TURN = 36000  # 0.01° units
MICROSECONDS_PER_HOUR = 3_600_000_000
NS_PER_HOUR = MICROSECONDS_PER_HOUR * 1000

LASER_DTYPE = np.dtype([("distance", "<u2"), ("intensity", "u1")])
BLOCK_DTYPE = np.dtype([("block_id", "<u2"), ("azimuth", "<u2"), ("lasers", LASER_DTYPE, (LASERS_PER_BLOCK,))])
PACKET_DTYPE = np.dtype([
    ("blocks", BLOCK_DTYPE, (BLOCKS_PER_PACKET,)),
    ("timestamp_us", "<u4"),
    ("status", "u1", (2,)),
])
assert BLOCK_DTYPE.itemsize == BLOCK_SIZE and PACKET_DTYPE.itemsize == PACKET_SIZE

# Block ids and rotational positions of all 12 blocks plus the time stamp, in one unpack.
HEADER_STRUCT = struct.Struct("<" + "HH96x" * BLOCKS_PER_PACKET + "I2x")
EXPECTED_BLOCK_IDS = (UPPER_BLOCK_ID, LOWER_BLOCK_ID) * FIRINGS_PER_PACKET


def rotational_position_from_azimuth_rad(azimuth_ccw_rad: np.ndarray) -> np.ndarray:
    """Our azimuth (counter-clockwise from +x, radians) -> Velodyne rotational position (0.01°, uint16)."""
    centideg = np.rint(np.rad2deg(np.asarray(azimuth_ccw_rad, dtype=np.float64)) * 100.0).astype(np.int64)
    return ((AZIMUTH_UNITS_PER_TURN - centideg) % AZIMUTH_UNITS_PER_TURN).astype(np.uint16)


def azimuth_rad_from_rotational_position(rotational_position: np.ndarray) -> np.ndarray:
    """Velodyne rotational position (0.01° clockwise from forward) -> our azimuth in [0, 2π) (radians)."""
    units = (AZIMUTH_UNITS_PER_TURN - np.asarray(rotational_position, dtype=np.int64)) % AZIMUTH_UNITS_PER_TURN
    return units * (math.pi / (AZIMUTH_UNITS_PER_TURN / 2))


def timestamp_us_of_hour(stamp_ns: int) -> int:
    """The packet's time field for ``stamp_ns``: whole µs since the top of the hour (sub-µs truncated)."""
    if stamp_ns < 0:
        raise ValueError(f"stamp_ns must be ≥ 0, got {stamp_ns}")
    return (stamp_ns // 1000) % MICROSECONDS_PER_HOUR


def resolve_timestamp_ns(timestamp_us: int, reference_ns: int) -> int:
    """The full time of a packet stamped ``timestamp_us`` after the top of *some* hour.

    The hour is the one that puts the result nearest ``reference_ns`` (a clock in the same time base as
    the sensor's, e.g. GPS-disciplined UTC on the vehicle, simulated time in the simulator); the
    answer is right while the reference is within ±30 min of the packet's true time. Never negative."""
    hours = round((reference_ns - timestamp_us * 1000) / NS_PER_HOUR)
    return max(0, hours) * NS_PER_HOUR + timestamp_us * 1000
