"""The DBC matches the protocol contract (docs/can_protocol.md) field by field."""

import cantools
import pytest

from can_dbc.database import bus_baudrate_bps, cycle_time_ns, load_database
from can_dbc.values import SIGNAL_ENUMS

# (id, name, sender, cycle ms) straight from the contract table.
MESSAGES = [
    (0x080, "ESTOP", "ESTOP_UNIT", 50),
    (0x088, "OPERATOR_REQUEST", "OPERATOR_PANEL", 100),
    (0x100, "TRACK_SPEED_CMD", "CONTROLLER", 10),
    (0x101, "CONTROLLER_HEARTBEAT", "CONTROLLER", 50),
    (0x200, "VEHICLE_STATUS", "VEHICLE_ECU", 20),
    (0x210, "IMU_RATES", "VEHICLE_ECU", 10),
    (0x211, "IMU_ACCEL", "VEHICLE_ECU", 10),
    (0x220, "ATTITUDE", "VEHICLE_ECU", 20),
    (0x230, "GNSS_LATITUDE", "VEHICLE_ECU", 100),
    (0x231, "GNSS_LONGITUDE", "VEHICLE_ECU", 100),
    (0x232, "GNSS_STATUS", "VEHICLE_ECU", 100),
    (0x233, "GNSS_VELOCITY", "VEHICLE_ECU", 100),
]

# (message, signal, start bit, length, signed, scale, offset, unit) from the contract table.
SIGNALS = [
    ("ESTOP", "ESTOP_ACTIVE", 0, 1, False, 1, 0, None),
    ("ESTOP", "ESTOP_SOURCE", 1, 3, False, 1, 0, None),
    ("OPERATOR_REQUEST", "REQUEST", 0, 2, False, 1, 0, None),
    ("TRACK_SPEED_CMD", "LEFT_SPEED_CMD", 0, 16, True, 0.001, 0, "m/s"),
    ("TRACK_SPEED_CMD", "RIGHT_SPEED_CMD", 16, 16, True, 0.001, 0, "m/s"),
    ("TRACK_SPEED_CMD", "ENABLE", 32, 1, False, 1, 0, None),
    ("CONTROLLER_HEARTBEAT", "GATE_STATE", 0, 3, False, 1, 0, None),
    ("CONTROLLER_HEARTBEAT", "FAULTS", 8, 16, False, 1, 0, None),
    ("CONTROLLER_HEARTBEAT", "LOOP_OVERRUNS", 24, 8, False, 1, 0, None),
    ("VEHICLE_STATUS", "DRIVE_MODE", 0, 2, False, 1, 0, None),
    ("VEHICLE_STATUS", "VEHICLE_FAULTS", 8, 8, False, 1, 0, None),
    ("VEHICLE_STATUS", "LEFT_SPEED_MEAS", 16, 16, True, 0.001, 0, "m/s"),
    ("VEHICLE_STATUS", "RIGHT_SPEED_MEAS", 32, 16, True, 0.001, 0, "m/s"),
    ("IMU_RATES", "GYRO_X", 0, 16, True, 0.0001, 0, "rad/s"),
    ("IMU_RATES", "GYRO_Y", 16, 16, True, 0.0001, 0, "rad/s"),
    ("IMU_RATES", "GYRO_Z", 32, 16, True, 0.0001, 0, "rad/s"),
    ("IMU_ACCEL", "ACCEL_X", 0, 16, True, 0.002, 0, "m/s^2"),
    ("IMU_ACCEL", "ACCEL_Y", 16, 16, True, 0.002, 0, "m/s^2"),
    ("IMU_ACCEL", "ACCEL_Z", 32, 16, True, 0.002, 0, "m/s^2"),
    ("ATTITUDE", "ROLL", 0, 16, True, 0.0001, 0, "rad"),
    ("ATTITUDE", "PITCH", 16, 16, True, 0.0001, 0, "rad"),
    ("ATTITUDE", "YAW", 32, 16, True, 0.0001, 0, "rad"),
    ("GNSS_LATITUDE", "LATITUDE", 0, 32, True, 1e-7, 0, "deg"),
    ("GNSS_LATITUDE", "ALTITUDE", 32, 16, False, 0.1, -1000, "m"),
    ("GNSS_LONGITUDE", "LONGITUDE", 0, 32, True, 1e-7, 0, "deg"),
    ("GNSS_LONGITUDE", "HORIZONTAL_STD", 32, 16, False, 0.001, 0, "m"),
    ("GNSS_STATUS", "FIX_TYPE", 0, 3, False, 1, 0, None),
    ("GNSS_STATUS", "SATELLITES", 8, 6, False, 1, 0, None),
    ("GNSS_STATUS", "HDOP", 16, 12, False, 0.01, 0, None),
    ("GNSS_VELOCITY", "VEL_EAST", 0, 16, True, 0.001, 0, "m/s"),
    ("GNSS_VELOCITY", "VEL_NORTH", 16, 16, True, 0.001, 0, "m/s"),
    ("GNSS_VELOCITY", "VEL_UP", 32, 16, True, 0.001, 0, "m/s"),
]

# Value tables of the contract.
CHOICES = {
    ("ESTOP", "ESTOP_SOURCE"): {0: "NONE", 1: "REMOTE", 2: "BUTTON", 3: "ECU"},
    ("OPERATOR_REQUEST", "REQUEST"): {0: "NONE", 1: "ENGAGE", 2: "DISENGAGE", 3: "RESET_ESTOP"},
    ("TRACK_SPEED_CMD", "ENABLE"): {0: "INACTIVE", 1: "ACTIVE"},
    ("CONTROLLER_HEARTBEAT", "GATE_STATE"): {0: "DISENGAGED", 1: "ENGAGED", 2: "SOFT_STOP", 3: "ESTOP"},
    ("VEHICLE_STATUS", "DRIVE_MODE"): {0: "MANNED", 1: "UNMANNED", 2: "ESTOP"},
    ("GNSS_STATUS", "FIX_TYPE"): {0: "NO_FIX", 1: "GPS", 2: "DGPS", 4: "RTK_FIXED", 5: "RTK_FLOAT"},
}


def test_exactly_the_contract_messages(db):
    assert sorted((m.frame_id, m.name) for m in db.messages) == [(i, n) for i, n, _, _ in MESSAGES]


@pytest.mark.parametrize(("frame_id", "name", "sender", "cycle_ms"), MESSAGES)
def test_message_id_sender_cycle_dlc(db, frame_id, name, sender, cycle_ms):
    m = db.get_message_by_name(name)
    assert m.frame_id == frame_id and not m.is_extended_frame
    assert m.senders == [sender]
    assert m.cycle_time == cycle_ms
    assert cycle_time_ns(db, name) == cycle_ms * 1_000_000  # e.g. 20 ms -> 20 000 000 ns
    assert m.length == 8


@pytest.mark.parametrize("name", [n for _, n, _, _ in MESSAGES])
def test_every_message_has_counter_bits_48_to_51_and_crc_byte_7(db, name):
    m = db.get_message_by_name(name)
    counter, crc = m.get_signal_by_name("COUNTER"), m.get_signal_by_name("CRC")
    assert (counter.start, counter.length, counter.is_signed, counter.byte_order) == (48, 4, False, "little_endian")
    assert (crc.start, crc.length, crc.is_signed, crc.byte_order) == (56, 8, False, "little_endian")
    # Payload signals of the contract plus COUNTER and CRC — and on the two safety messages the authenticator's
    # FRESHNESS (bits 8–23) and MAC (24–47) — nothing else.
    contract = {s for msg, s, *_ in SIGNALS if msg == name}
    e2e = {"COUNTER", "CRC"} | ({"FRESHNESS", "MAC"} if name in ("ESTOP", "OPERATOR_REQUEST") else set())
    assert {s.name for s in m.signals} == contract | e2e
    if name in ("ESTOP", "OPERATOR_REQUEST"):
        fv, mac = m.get_signal_by_name("FRESHNESS"), m.get_signal_by_name("MAC")
        assert (fv.start, fv.length, mac.start, mac.length) == (8, 16, 24, 24)


@pytest.mark.parametrize(("message", "signal", "start", "length", "signed", "scale", "offset", "unit"), SIGNALS)
def test_signal_layout(db, message, signal, start, length, signed, scale, offset, unit):
    s = db.get_message_by_name(message).get_signal_by_name(signal)
    assert (s.start, s.length, s.is_signed, s.byte_order) == (start, length, signed, "little_endian")
    assert s.scale == pytest.approx(scale, rel=1e-12) and s.offset == offset
    assert s.unit == unit


def test_ranges_of_the_contract_and_of_the_raw_fields(db):
    cmd = db.get_message_by_name("TRACK_SPEED_CMD")
    # ±10 m/s: raw ±10 000 fits an int16 (±32 767).
    assert (cmd.get_signal_by_name("LEFT_SPEED_CMD").minimum, cmd.get_signal_by_name("LEFT_SPEED_CMD").maximum) == (-10, 10)
    alt = db.get_message_by_name("GNSS_LATITUDE").get_signal_by_name("ALTITUDE")
    # uint16 at 0.1 m, offset −1000: −1000 .. 65535 × 0.1 − 1000 = 5553.5 m.
    assert (alt.minimum, alt.maximum) == (-1000, 5553.5)
    lon = db.get_message_by_name("GNSS_LONGITUDE").get_signal_by_name("LONGITUDE")
    # ±180° at 1e-7: raw ±1.8e9 < 2^31 = 2.147e9.
    assert (lon.minimum, lon.maximum) == (-180, 180) and 180 / 1e-7 < 2**31
    yaw = db.get_message_by_name("ATTITUDE").get_signal_by_name("YAW")
    # ±π must fit: int16 at 1e-4 rad spans ±3.2767 rad > π = 3.14159.
    assert yaw.minimum <= -3.14159266 and yaw.maximum >= 3.14159266


@pytest.mark.parametrize(("key", "choices"), CHOICES.items())
def test_value_tables_and_python_enums(db, key, choices):
    s = db.get_message_by_name(key[0]).get_signal_by_name(key[1])
    assert {int(k): str(v) for k, v in s.choices.items()} == choices
    assert {e.value: e.name for e in SIGNAL_ENUMS[key]} == choices


def test_only_the_listed_signals_have_value_tables(db):
    with_choices = {(m.name, s.name) for m in db.messages for s in m.signals if s.choices}
    assert with_choices == set(CHOICES)


def test_nodes_and_bus_speed(db):
    assert [n.name for n in db.nodes] == ["CONTROLLER", "VEHICLE_ECU", "ESTOP_UNIT", "OPERATOR_PANEL"]
    assert bus_baudrate_bps(db) == 500_000


def test_strict_load_rejects_overlapping_signals():
    # The same strict loader must catch a layout error: GYRO_Y moved onto GYRO_X's bits.
    from importlib import resources

    text = resources.files("can_dbc").joinpath("tracked_vehicle.dbc").read_text()
    broken = text.replace(" SG_ GYRO_Y : 16|16@1-", " SG_ GYRO_Y : 8|16@1-")
    assert broken != text
    with pytest.raises(cantools.database.UnsupportedDatabaseFormatError, match="GYRO"):
        cantools.database.load_string(broken, database_format="dbc", strict=True)


def test_each_load_returns_a_fresh_database():
    assert load_database() is not load_database()


def test_cycle_time_of_unknown_message_names_the_known_ones(db):
    with pytest.raises(KeyError, match="unknown CAN message 'NOPE'.*VEHICLE_STATUS"):
        cycle_time_ns(db, "NOPE")


def test_vehicle_fault_flags_match_the_dbc_comment(db):
    import re

    from can_dbc.values import VehicleFault

    comment = db.get_message_by_name("VEHICLE_STATUS").get_signal_by_name("VEHICLE_FAULTS").comment
    bits = {name: 1 << int(bit) for bit, name in re.findall(r"bit (\d) (\w+)", comment)}
    assert bits == {f.name: f.value for f in VehicleFault}  # DRIVE_LEFT 1, DRIVE_RIGHT 2, ..., OVERTEMP 16
