"""A vehicle's own CAN protocol through the signal map (can_dbc/vehicle_protocol.py, signal_routes.py), on three
DBC files of opendbc's public collection (tests/data/third_party/opendbc/): the comma body's drive messages with
its checksum and counter, GMLAN's 29-bit ids, a Toyota message with Toyota's checksum and mph. Values go out
through the controller's encoder and come back through the receiver's checks as the controller's own messages."""

from __future__ import annotations

from pathlib import Path

import can
import cantools
import pytest

from can_dbc.protection import MessageProtection, checksum
from can_dbc.signal_map import SignalMap
from can_dbc.signal_routes import ProtocolEncoder
from can_dbc.vehicle_protocol import (
    ProtocolError,
    build_protocol,
    builtin_protocol,
    controller_limits_from,
    load_protocol,
)
from foundation.config import parse_config
from vehicle.can_io.rx_validator import RxReason, RxValidator
from vehicle.can_io.transmitter import CanTransmitter, allowed_ids_for_sender

DATA = Path(__file__).resolve().parents[1] / "data"
OPENDBC = DATA / "third_party" / "opendbc"
BODY, GM, TOYOTA = OPENDBC / "comma_body.dbc", OPENDBC / "gm_global_a_lowspeed_1818125.dbc", \
    OPENDBC / "toyota_prius_2010_pt.dbc"
BODY_MAP = DATA / "vehicle_protocols" / "comma_body.toml"
LIMITS = controller_limits_from(30.0 / 3.6)  # the default vehicle: 8.333 m/s per track
MS = 1_000_000
BUILTIN_CRC = {"scheme": "crc8_sae_j1850"}


@pytest.fixture(scope="module")
def body():
    return load_protocol([BODY, "builtin"], BODY_MAP, LIMITS)


def smap(messages: dict, vehicle_messages: dict) -> SignalMap:
    return parse_config({"messages": messages, "vehicle_messages": vehicle_messages}, SignalMap)


def frame_checksum_ok(dbc_path: Path, msg: can.Message, scheme: str) -> bool:
    """The checksum of ``msg`` recomputed from its bytes with the vehicle's DBC (cantools) and the named scheme."""
    message = cantools.database.load_file(dbc_path, strict=False).get_message_by_frame_id(msg.arbitration_id)
    data = bytearray(msg.data)
    got = data[-1]
    data[-1] = 0
    want = checksum(MessageProtection(scheme=scheme, checksum_signal="CHECKSUM"), msg.arbitration_id, bytes(data),
                    frozenset({len(data) - 1}))
    return message is not None and got == want


# -- the built-in protocol ----------------------------------------------------------------------------------


def test_the_builtin_configuration_is_the_identity_on_every_message():
    p = builtin_protocol()
    assert p.identity and len(p.messages) == 12  # every message of tracked_vehicle.dbc, onto itself
    assert p.sent_frames() == {(0x100, False), (0x101, False)}  # TRACK_SPEED_CMD and CONTROLLER_HEARTBEAT
    frames = ProtocolEncoder(p).encode("VEHICLE_STATUS", {"DRIVE_MODE": 1, "VEHICLE_FAULTS": 0,
                                                          "LEFT_SPEED_MEAS": 1.5, "RIGHT_SPEED_MEAS": -0.25})
    assert [f.arbitration_id for f in frames] == [0x200]  # one frame, the built-in id
    rx = RxValidator(p, ["VEHICLE_STATUS"])
    result = rx.accept(frames[0], 0)
    assert result.ok and result.messages == (("VEHICLE_STATUS", {"DRIVE_MODE": 1, "VEHICLE_FAULTS": 0,
                                                                  "LEFT_SPEED_MEAS": 1.5, "RIGHT_SPEED_MEAS": -0.25}),)


# -- comma body: its checksum and counter through the map ---------------------------------------------------


def test_track_speed_commands_become_the_bodys_torque_frames_with_its_checksum(body):
    enc = ProtocolEncoder(body)
    frames = [enc.encode("TRACK_SPEED_CMD", {"LEFT_SPEED_CMD": 1.234, "RIGHT_SPEED_CMD": -2.5, "ENABLE": 1})[0]
              for _ in range(17)]
    f = frames[0]
    assert f.arbitration_id == 0x250 and not f.is_extended_id and f.dlc == 6  # TORQUE_CMD: 592, 6 bytes
    decoded = cantools.database.load_file(BODY).decode_message(0x250, bytes(f.data))
    assert decoded["TORQUE_L"] == 123 and decoded["TORQUE_R"] == -250  # 1.234 × 100 = 123.4 → 123; −2.5 × 100
    assert [cantools.database.load_file(BODY).decode_message(0x250, bytes(x.data))["COUNTER"] for x in frames] \
        == [*range(16), 0]  # +1 per frame, mod 16 (a 4-bit counter)
    assert all(frame_checksum_ok(BODY, x, "comma_body") for x in frames)
    # the vehicle's side reads it back as the controller's message: 123 / 100, −250 / 100; ENABLE is the map's constant
    rx = RxValidator(body, ["TRACK_SPEED_CMD"])
    result = rx.accept(frames[0], 0)
    assert result.ok and result.messages == (("TRACK_SPEED_CMD", {"LEFT_SPEED_CMD": 1.23, "RIGHT_SPEED_CMD": -2.5,
                                                                   "ENABLE": 1.0}),)
    assert body.sent_frames() == {(0x250, False)}  # the body has no heartbeat: only TORQUE_CMD is sent


def test_vehicle_status_joins_two_vehicle_messages_while_both_are_fresh(body):
    vehicle = ProtocolEncoder(body, clip=True)
    frames = vehicle.encode("VEHICLE_STATUS", {"DRIVE_MODE": 0, "VEHICLE_FAULTS": 4, "LEFT_SPEED_MEAS": 2.0,
                                               "RIGHT_SPEED_MEAS": -1.0})
    by_id = {f.arbitration_id: f for f in frames}
    assert set(by_id) == {0x201, 0x202}  # MOTORS_DATA (the trigger) and VAR_VALUES
    raw = cantools.database.load_file(BODY).decode_message(0x201, bytes(by_id[0x201].data))
    assert raw["SPEED_L"] == 233 and raw["SPEED_R"] == -116  # 2.0 × 116.455 = 232.9 → 233; −116.455 → −116
    assert frame_checksum_ok(BODY, by_id[0x201], "comma_body")
    rx = RxValidator(body, ["VEHICLE_STATUS"])
    first = rx.accept(by_id[0x201], 0)  # MOTORS_DATA before any VAR_VALUES: nothing to join yet
    assert first.ok and first.messages == ()
    assert rx.accept(by_id[0x202], 1 * MS).ok  # VAR_VALUES: latched, not the trigger
    again = vehicle.encode("VEHICLE_STATUS", {"DRIVE_MODE": 0, "VEHICLE_FAULTS": 4, "LEFT_SPEED_MEAS": 2.0,
                                              "RIGHT_SPEED_MEAS": -1.0})
    motors = next(f for f in again if f.arbitration_id == 0x201)
    (name, signals), = rx.accept(motors, 20 * MS).messages
    assert name == "VEHICLE_STATUS" and signals["DRIVE_MODE"] == 0 and signals["VEHICLE_FAULTS"] == 4
    assert signals["LEFT_SPEED_MEAS"] == pytest.approx(233 / 116.455) and signals["RIGHT_SPEED_MEAS"] == \
        pytest.approx(-116 / 116.455)
    # VAR_VALUES last arrived at 1 ms; its timeout is 3 × 20 ms: at 62 ms it is stale, so no VEHICLE_STATUS
    later = next(f for f in vehicle.encode("VEHICLE_STATUS", {"DRIVE_MODE": 0, "VEHICLE_FAULTS": 4,
                                                             "LEFT_SPEED_MEAS": 2.0, "RIGHT_SPEED_MEAS": -1.0})
                 if f.arbitration_id == 0x201)
    assert rx.accept(later, 62 * MS).messages == () and rx._router.incomplete["VEHICLE_STATUS"] == 2


def test_a_bad_body_checksum_or_a_skipped_counter_is_rejected_and_lost_frames_counted(body):
    vehicle = ProtocolEncoder(body, clip=True)
    status = {"DRIVE_MODE": 1, "VEHICLE_FAULTS": 0, "LEFT_SPEED_MEAS": 0.5, "RIGHT_SPEED_MEAS": 0.5}
    motors = [next(f for f in vehicle.encode("VEHICLE_STATUS", status) if f.arbitration_id == 0x201)
              for _ in range(4)]
    rx = RxValidator(body, ["VEHICLE_STATUS"])
    assert rx.accept(motors[0], 0).ok
    flipped = can.Message(arbitration_id=0x201, data=bytes([motors[1].data[0] ^ 0x01]) + bytes(motors[1].data[1:]),
                          is_extended_id=False)
    assert rx.accept(flipped, 20 * MS).reason is RxReason.BAD_CRC
    assert rx.accept(motors[3], 40 * MS).ok  # counter 0 → 3: two frames lost (≤ max_delta 3), counted
    assert rx.lost_frames["MOTORS_DATA"] == 2
    motors += [next(f for f in vehicle.encode("VEHICLE_STATUS", status) if f.arbitration_id == 0x201)
               for _ in range(5)]
    assert rx.accept(motors[8], 60 * MS).reason is RxReason.SKIPPED_COUNTER  # counter 3 → 8: step 5 > 3
    # a DRIVE_MODE the map has no name for: ENABLE_MOTORS is 1 bit, both values named — an unnamed FAULT is fine
    assert dict(rx.rejections) == {("MOTORS_DATA", "BAD_CRC"): 1, ("MOTORS_DATA", "SKIPPED_COUNTER"): 1}


# -- GMLAN: 29-bit ids -------------------------------------------------------------------------------------


GM_MAP = {
    "CONTROLLER_HEARTBEAT": {"signals": {
        "GATE_STATE": {"message": "Environment_Id_Resp_1_LS", "signal": "EnvIdRspSt1"},
        "FAULTS": {"message": "Environment_Id_Resp_1_LS", "signal": "EnvIdRsp1"},
        "LOOP_OVERRUNS": {"constant": 0}}},
    "ATTITUDE": {"signals": {
        "YAW": {"message": "Compass_Status_LS", "signal": "CmpsCrHding"},
        "ROLL": {"constant": 0.0}, "PITCH": {"constant": 0.0}}},
}
GM_VEHICLE = {"Environment_Id_Resp_1_LS": {"protection": {"scheme": "none"}},
              "Compass_Status_LS": {"protection": {"scheme": "none"}, "cycle_time_ms": 100}}


def test_29_bit_messages_are_sent_as_extended_frames_and_read_back():
    p = build_protocol([GM], smap(GM_MAP, GM_VEHICLE))
    hb = ProtocolEncoder(p).encode("CONTROLLER_HEARTBEAT", {"GATE_STATE": 2, "FAULTS": 0xA5C3, "LOOP_OVERRUNS": 7})
    assert len(hb) == 1 and hb[0].is_extended_id and hb[0].arbitration_id == 0x304000  # 2152742912 less the flag
    assert cantools.database.load_file(GM, strict=False).decode_message(0x304000, bytes(hb[0].data)) == \
        {"EnvIdRsp1": 0xA5C3, "EnvIdRspSt1": 2}
    sent = allowed_ids_for_sender(p)
    assert sent == {(0x304000, True)}
    bus = can.Bus(interface="virtual", channel="tests-can:gm29", receive_own_messages=False)
    try:
        tx = CanTransmitter(bus, sent)
        assert tx.send(hb[0])  # the extended id is allow-listed
        assert not tx.send(can.Message(arbitration_id=0x304000 & 0x7FF, data=hb[0].data, is_extended_id=False))
    finally:
        bus.shutdown()
    # deg on the vehicle, rad in the controller: 0.1 rad = 5.72958° → round(5.72958 / 0.0054932) = 1043 steps
    att = ProtocolEncoder(p, clip=True).encode("ATTITUDE", {"ROLL": 0.0, "PITCH": 0.0, "YAW": 0.1})
    assert att[0].is_extended_id
    (name, signals), = RxValidator(p, ["ATTITUDE"]).accept(att[0], 0).messages
    assert name == "ATTITUDE" and signals["YAW"] == pytest.approx(1043 * 0.0054932 * 3.141592653589793 / 180)


# -- Toyota: its checksum and mph ----------------------------------------------------------------------------


def test_a_toyota_checksum_and_mph_round_trip():
    m = {"GNSS_VELOCITY": {"signals": {"VEL_EAST": {"message": "SPEED", "signal": "SPEED"},
                                       "VEL_NORTH": {"constant": 0.0}, "VEL_UP": {"constant": 0.0}}}}
    p = build_protocol([TOYOTA], smap(m, {"SPEED": {"protection": {"scheme": "toyota", "counter_signal": None,
                                                                   "checksum_signal": "CHECKSUM"},
                                                    "cycle_time_ms": 20}}))
    (f,) = ProtocolEncoder(p, clip=True).encode("GNSS_VELOCITY", {"VEL_EAST": 10.0, "VEL_NORTH": 0.0, "VEL_UP": 0.0})
    assert f.arbitration_id == 180 and frame_checksum_ok(TOYOTA, f, "toyota")
    # 10 m/s = 22.3694 mph → round(22.3694 / 0.0062) = 3608 → 22.3696 mph → 10.0001 m/s
    assert cantools.database.load_file(TOYOTA).decode_message(180, bytes(f.data))["SPEED"] == pytest.approx(3608 * 0.0062)
    rx = RxValidator(p, ["GNSS_VELOCITY"])
    (_, signals), = rx.accept(f, 0).messages
    assert signals["VEL_EAST"] == pytest.approx(3608 * 0.0062 * 0.44704)
    broken = can.Message(arbitration_id=180, data=bytes([f.data[0] ^ 0x80]) + bytes(f.data[1:]), is_extended_id=False)
    assert rx.accept(broken, 20 * MS).reason is RxReason.BAD_CRC


# -- refusals: each names the message and the signal ----------------------------------------------------------


def _body_map(**change) -> tuple[dict, dict]:
    import tomllib

    raw = tomllib.loads(BODY_MAP.read_text())
    messages, vehicle = raw["messages"], raw["vehicle_messages"]
    for key, value in change.items():
        target, _, name = key.partition("__")
        (messages if target == "m" else vehicle)[name] = value
    return messages, vehicle


BODY_SPEEDS = {"message": "MOTORS_DATA", "signal": "SPEED_L", "factor": 116.455}
REFUSALS = {
    "unknown controller message": (
        {"m__BRAKE_CMD": {"to": "TORQUE_CMD"}}, "[messages.BRAKE_CMD]: not a controller message"),
    "unknown controller signal": (
        {"m__ESTOP": {"to": "ESTOP", "signals": {"ESTOP_LEVEL": {"constant": 0}}}},
        "ESTOP_LEVEL is not a signal of ESTOP"),
    "unmapped controller signal": (
        {"m__ESTOP": {"signals": {"ESTOP_ACTIVE": {"message": "ESTOP"}}}},
        "ESTOP.ESTOP_SOURCE is not mapped"),
    "vehicle message missing": (
        {"m__ESTOP": {"to": "ESTOPP"}}, "vehicle message 'ESTOPP' is not in [can] dbc"),
    "vehicle signal missing": (
        {"m__TRACK_SPEED_CMD": {"signals": {"LEFT_SPEED_CMD": {"message": "TORQUE_CMD", "signal": "TORQUE_LL",
                                                               "factor": 100.0},
                                            "RIGHT_SPEED_CMD": {"message": "TORQUE_CMD", "signal": "TORQUE_R",
                                                                "factor": 100.0},
                                            "ENABLE": {"constant": 1}}}},
        "TRACK_SPEED_CMD.LEFT_SPEED_CMD -> TORQUE_CMD.TORQUE_LL: TORQUE_CMD has no signal 'TORQUE_LL'; did you mean "
        "TORQUE_L"),
    "no protection named": (
        {"v__MOTORS_DATA": None}, "vehicle message MOTORS_DATA has no [vehicle_messages.MOTORS_DATA] protection"),
    "checksum width": (
        {"v__TORQUE_CMD": {"protection": {"scheme": "honda", "counter_signal": "COUNTER",
                                          "checksum_signal": "CHECKSUM"}}},
        "honda needs a 4-bit checksum; signal CHECKSUM has 8 bits"),
    "covered byte outside": (
        {"v__TORQUE_CMD": {"protection": {"scheme": "crc8_autosar", "counter_signal": "COUNTER",
                                          "checksum_signal": "CHECKSUM", "covered_bytes": [0, 1, 6]}}},
        "covered_bytes [6] lie outside its 6 bytes"),
    "covered byte is the checksum": (
        {"v__TORQUE_CMD": {"protection": {"scheme": "crc8_autosar", "counter_signal": "COUNTER",
                                          "checksum_signal": "CHECKSUM", "covered_bytes": [0, 5]}}},
        "covered_bytes [5] hold the checksum CHECKSUM"),
    "received without a cycle time": (
        {"v__VAR_VALUES": {"protection": {"scheme": "none"}}}, "VAR_VALUES is received but has no cycle time"),
    "units do not convert": (
        {"m__VEHICLE_STATUS": {"trigger": "MOTORS_DATA", "signals": {
            "LEFT_SPEED_MEAS": {"message": "MOTORS_DATA", "signal": "SPEED_L"},
            "RIGHT_SPEED_MEAS": {"message": "MOTORS_DATA", "signal": "SPEED_R", "factor": 116.455},
            "DRIVE_MODE": {"message": "VAR_VALUES", "signal": "ENABLE_MOTORS", "values": {"MANNED": 0, "UNMANNED": 1}},
            "VEHICLE_FAULTS": {"message": "VAR_VALUES", "signal": "FAULT"}}}},
        "VEHICLE_STATUS.LEFT_SPEED_MEAS (m/s) -> MOTORS_DATA.SPEED_L (no unit): the units do not convert"),
    "sent range outside the vehicle's": (
        {"m__TRACK_SPEED_CMD": {"signals": {"LEFT_SPEED_CMD": {"message": "TORQUE_CMD", "signal": "TORQUE_L",
                                                               "factor": 150.0},
                                            "RIGHT_SPEED_CMD": {"message": "TORQUE_CMD", "signal": "TORQUE_R",
                                                                "factor": 100.0},
                                            "ENABLE": {"constant": 1}}}},
        # ±8.333 m/s × 150 = ±1250 > the DBC's ±1000
        "the controller sends TRACK_SPEED_CMD.LEFT_SPEED_CMD in [-8.33333, 8.33333] m/s, which is [-1250, 1250] on "
        "TORQUE_CMD.TORQUE_L, outside its DBC range [-1000, 1000]"),
    "received range too narrow": (
        {"m__VEHICLE_STATUS": {"trigger": "MOTORS_DATA", "signals": {
            "LEFT_SPEED_MEAS": {"message": "MOTORS_DATA", "signal": "SPEED_L", "factor": 200.0},
            "RIGHT_SPEED_MEAS": {"message": "MOTORS_DATA", "signal": "SPEED_R", "factor": 116.455},
            "DRIVE_MODE": {"message": "VAR_VALUES", "signal": "ENABLE_MOTORS", "values": {"MANNED": 0, "UNMANNED": 1}},
            "VEHICLE_FAULTS": {"message": "VAR_VALUES", "signal": "FAULT"}}}},
        # ±1000 rpm / 200 = ±5 m/s < the ±8.333 m/s the gate must see
        "MOTORS_DATA.SPEED_L shows VEHICLE_STATUS.LEFT_SPEED_MEAS only within [-5, 5] m/s; the controller must see "
        "[-8.33333, 8.33333] m/s"),
    "enumeration value the vehicle cannot say": (
        {"m__TRACK_SPEED_CMD": {"signals": {"LEFT_SPEED_CMD": {"message": "TORQUE_CMD", "signal": "TORQUE_L",
                                                               "factor": 100.0},
                                            "RIGHT_SPEED_CMD": {"message": "TORQUE_CMD", "signal": "TORQUE_R",
                                                                "factor": 100.0},
                                            "ENABLE": {"message": "TORQUE_CMD", "signal": "COUNTER",
                                                       "values": {"ACTIVE": 1}}}}},
        "TRACK_SPEED_CMD.ENABLE -> TORQUE_CMD.COUNTER: that signal is the message's counter"),
    "sent signal nothing fills": (
        {"m__TRACK_SPEED_CMD": {"signals": {"LEFT_SPEED_CMD": {"message": "TORQUE_CMD", "signal": "TORQUE_L",
                                                               "factor": 100.0},
                                            "RIGHT_SPEED_CMD": {"constant": 0.0}, "ENABLE": {"constant": 1}}}},
        "the controller sends TORQUE_CMD, but nothing fills TORQUE_CMD.TORQUE_R"),
    "two controller signals on one sent signal": (
        {"m__TRACK_SPEED_CMD": {"signals": {"LEFT_SPEED_CMD": {"message": "TORQUE_CMD", "signal": "TORQUE_L",
                                                               "factor": 100.0},
                                            "RIGHT_SPEED_CMD": {"message": "TORQUE_CMD", "signal": "TORQUE_L",
                                                                "factor": 100.0},
                                            "ENABLE": {"constant": 1}}}},
        "TORQUE_CMD.TORQUE_L is sent from both TRACK_SPEED_CMD.LEFT_SPEED_CMD and TRACK_SPEED_CMD.RIGHT_SPEED_CMD"),
    "both directions on one message": (
        {"m__ESTOP": {"signals": {"ESTOP_ACTIVE": {"message": "TORQUE_CMD", "signal": "TORQUE_L"},
                                  "ESTOP_SOURCE": {"constant": 0}}}, "v__ESTOP": None},
        "vehicle message TORQUE_CMD carries both what the controller sends (TRACK_SPEED_CMD) and what it receives "
        "(ESTOP)"),
    "a protection nothing uses": (
        {"v__BODY_DATA": {"protection": {"scheme": "none"}}},
        "[vehicle_messages.BODY_DATA]: no mapped signal uses this message"),
}


@pytest.mark.parametrize("case", list(REFUSALS))
def test_a_map_that_does_not_fit_is_refused_by_name(case):
    change, expected = REFUSALS[case]
    messages, vehicle = _body_map(**{k: v for k, v in change.items()})
    vehicle = {k: v for k, v in vehicle.items() if v is not None}
    with pytest.raises(ProtocolError) as err:
        build_protocol([BODY, "builtin"], smap(messages, vehicle), LIMITS)
    assert expected in str(err.value), str(err.value)


def test_a_coarse_signal_is_refused_for_its_resolution():
    m = {"VEHICLE_STATUS": {"trigger": "Long_Range_Radar_add_info_LS", "signals": {
        "LEFT_SPEED_MEAS": {"message": "Long_Range_Radar_add_info_LS", "signal": "RtLnChngThrtAprchSpd"},
        "RIGHT_SPEED_MEAS": {"constant": 0.0}, "DRIVE_MODE": {"constant": "UNMANNED"},
        "VEHICLE_FAULTS": {"constant": 0}}}}
    import cantools as ct

    owner = next(msg.name for msg in ct.database.load_file(GM, strict=False).messages
                 if any(s.name == "RtLnChngThrtAprchSpd" for s in msg.signals))
    m["VEHICLE_STATUS"]["trigger"] = owner
    m["VEHICLE_STATUS"]["signals"]["LEFT_SPEED_MEAS"]["message"] = owner
    with pytest.raises(ProtocolError) as err:
        build_protocol([GM], smap(m, {owner: {"protection": {"scheme": "none"}, "cycle_time_ms": 100}}), LIMITS)
    # 1 km/h per bit = 0.2778 m/s, more than 1 % of 8.333 m/s (0.0833)
    assert f"{owner}.RtLnChngThrtAprchSpd resolves VEHICLE_STATUS.LEFT_SPEED_MEAS to 0.277778 m/s, coarser than 1 % " \
           "of its limit 8.33333 m/s" in str(err.value)


def test_a_used_message_that_fails_cantools_strict_checks_is_refused_by_name():
    m = {"ESTOP": {"signals": {"ESTOP_ACTIVE": {"message": "Unlock_Key_Store_Crypt_2_LS",
                                                "signal": "UlckKyStrCrptoDt2M"}, "ESTOP_SOURCE": {"constant": 0}}}}
    with pytest.raises(ProtocolError) as err:
        build_protocol([GM], smap(m, {"Unlock_Key_Store_Crypt_2_LS": {"protection": {"scheme": "none"},
                                                                      "cycle_time_ms": 50}}))
    assert "vehicle message Unlock_Key_Store_Crypt_2_LS" in str(err.value) and "overlapping" in str(err.value)


def test_bad_dbc_files_are_refused_by_name(tmp_path):
    with pytest.raises(ProtocolError, match="missing.dbc is not a file"):
        load_protocol([tmp_path / "missing.dbc"], BODY_MAP)
    broken = tmp_path / "broken.dbc"
    broken.write_text('VERSION ""\n\nBO_ 1 M: 8 X\n SG_ A : 0|8@1+ (1,0) [0|255 "" X\n')
    with pytest.raises(ProtocolError, match="broken.dbc is not a DBC cantools can read"):
        load_protocol([broken], BODY_MAP)
    empty = tmp_path / "empty.dbc"
    empty.write_text('VERSION ""\n\nNS_ :\n\nBS_:\n\nBU_:\n')
    with pytest.raises(ProtocolError, match="empty.dbc defines no message"):
        load_protocol([empty], BODY_MAP)
    with pytest.raises(ProtocolError, match="message ESTOP is defined in both builtin and builtin"):
        load_protocol(["builtin", "builtin"], BODY_MAP)
    with pytest.raises(ProtocolError, match="needs a \\[can\\] signal_map"):
        load_protocol([BODY, "builtin"], None)


def test_a_protocol_without_what_the_gate_needs_is_refused_at_the_controller():
    from vehicle.runtime.controller import check_feedback_coverage

    with pytest.raises(ProtocolError, match="gives no IMU_RATES: the estimator needs the yaw rate"):
        check_feedback_coverage({"VEHICLE_STATUS", "IMU_ACCEL", "ESTOP", "TRACK_SPEED_CMD"}, nmea=True)
    with pytest.raises(ProtocolError, match="gives no ESTOP: the gate needs the e-stop state"):
        check_feedback_coverage({"VEHICLE_STATUS", "IMU_RATES", "IMU_ACCEL", "ATTITUDE", "TRACK_SPEED_CMD"}, nmea=True)
    with pytest.raises(ProtocolError, match="no GNSS fix: map GNSS_LATITUDE and GNSS_LONGITUDE"):
        check_feedback_coverage({"VEHICLE_STATUS", "IMU_RATES", "IMU_ACCEL", "ESTOP", "ATTITUDE", "TRACK_SPEED_CMD"},
                                nmea=False)
