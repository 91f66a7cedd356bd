"""Representative signal values of every message of the protocol's DBC, with the raw fields they must pack to
(raw = round((value − offset) / scale)). Used by tests/can/test_packer.py (the packer -> parser round
trips) and tests/can/test_protection.py (the built-in CRC on every message), which pack the same frames."""

import math

from can_dbc.values import DriveMode, FixType, GateState, OperatorRequest, VehicleFault

ROUND_TRIPS = {
    "ESTOP": ({"ESTOP_ACTIVE": 1, "ESTOP_SOURCE": 2}, {"ESTOP_ACTIVE": 1, "ESTOP_SOURCE": 2}),
    "OPERATOR_REQUEST": ({"REQUEST": int(OperatorRequest.RESET_ESTOP)}, {"REQUEST": 3}),
    "TRACK_SPEED_CMD": (
        {"LEFT_SPEED_CMD": 1.234, "RIGHT_SPEED_CMD": -2.5, "ENABLE": 1},
        {"LEFT_SPEED_CMD": 1234, "RIGHT_SPEED_CMD": -2500, "ENABLE": 1},  # 1.234 / 0.001, −2.5 / 0.001
    ),
    "CONTROLLER_HEARTBEAT": (
        {"GATE_STATE": int(GateState.SOFT_STOP), "FAULTS": 0xA5C3, "LOOP_OVERRUNS": 255},
        {"GATE_STATE": 2, "FAULTS": 0xA5C3, "LOOP_OVERRUNS": 255},
    ),
    "VEHICLE_STATUS": (
        {"DRIVE_MODE": int(DriveMode.UNMANNED), "VEHICLE_FAULTS": int(VehicleFault.COMMAND_TIMEOUT | VehicleFault.OVERTEMP),
         "LEFT_SPEED_MEAS": -0.75, "RIGHT_SPEED_MEAS": 8.333},
        {"DRIVE_MODE": 1, "VEHICLE_FAULTS": 0b10100, "LEFT_SPEED_MEAS": -750, "RIGHT_SPEED_MEAS": 8333},  # bits 2 and 4
    ),
    "IMU_RATES": (
        {"GYRO_X": 0.0123, "GYRO_Y": -1.5708, "GYRO_Z": 3.2767},
        {"GYRO_X": 123, "GYRO_Y": -15708, "GYRO_Z": 32767},  # 0.0123 / 1e-4; the int16 maximum
    ),
    "IMU_ACCEL": (
        {"ACCEL_X": 0.5, "ACCEL_Y": -0.25, "ACCEL_Z": 9.806},
        {"ACCEL_X": 250, "ACCEL_Y": -125, "ACCEL_Z": 4903},  # 9.806 / 0.002 = 4903
    ),
    "ATTITUDE": (
        {"ROLL": 0.1745, "PITCH": -0.0873, "YAW": math.pi},
        {"ROLL": 1745, "PITCH": -873, "YAW": 31416},  # π / 1e-4 = 31415.93 -> 31416
    ),
    "GNSS_LATITUDE": (
        {"LATITUDE": 40.0512345, "ALTITUDE": 1234.5},
        {"LATITUDE": 400512345, "ALTITUDE": 22345},  # (1234.5 + 1000) / 0.1
    ),
    "GNSS_LONGITUDE": (
        {"LONGITUDE": -94.6012345, "HORIZONTAL_STD": 0.025},
        {"LONGITUDE": -946012345, "HORIZONTAL_STD": 25},
    ),
    "GNSS_STATUS": (
        {"FIX_TYPE": int(FixType.RTK_FIXED), "SATELLITES": 17, "HDOP": 0.87},
        {"FIX_TYPE": 4, "SATELLITES": 17, "HDOP": 87},
    ),
    "GNSS_VELOCITY": (
        {"VEL_EAST": 3.001, "VEL_NORTH": -4.002, "VEL_UP": 0.0},
        {"VEL_EAST": 3001, "VEL_NORTH": -4002, "VEL_UP": 0},
    ),
}
