"""Who drove when, read from a run's raw frames through the protocol the run recorded (/config/can_protocol):
a comma body vehicle's DRIVE_MODE lives in VAR_VALUES.ENABLE_MOTORS, completed by MOTORS_DATA — the built-in
DBC alone would see no VEHICLE_STATUS at all in these frames."""

from pathlib import Path

import orjson

from can_dbc.signal_routes import ProtocolEncoder
from can_dbc.vehicle_protocol import controller_limits_from, load_protocol, protocol_from_record
from lab.dataset.drive_mode import RawStatusReader, status_hold_ns
from vehicle.logging.can_channels import can_frame_fields, can_frame_json

DATA = Path(__file__).resolve().parents[1] / "data"
MS = 1_000_000


def _record(protocol) -> dict:
    """The /config/can_protocol record as write_can_protocol makes it (the DBC texts, the map)."""
    files = [{"file": "builtin", "sha256": "", "text": ""} if s == "builtin" else
             {"file": s, "sha256": "", "text": Path(s).read_text()} for s in protocol.sources]
    return orjson.loads(orjson.dumps({"identity": protocol.identity, "dbc": files,
                                      "signal_map": dict(protocol.signal_map)}))


def test_raw_frames_are_read_through_the_recorded_protocol():
    body = load_protocol([DATA / "third_party" / "opendbc" / "comma_body.dbc", "builtin"],
                         DATA / "vehicle_protocols" / "comma_body.toml", controller_limits_from(8.0))
    rebuilt = protocol_from_record(_record(body))
    assert rebuilt.describe() == body.describe() and not rebuilt.identity
    vehicle = ProtocolEncoder(body, clip=True)
    raw_payloads = []
    for k, mode in enumerate([0, 0, 0, 1, 1]):  # MANNED three times, then UNMANNED: 20 ms apart
        for frame in vehicle.encode("VEHICLE_STATUS", {"DRIVE_MODE": mode, "VEHICLE_FAULTS": 0,
                                                       "LEFT_SPEED_MEAS": 1.0, "RIGHT_SPEED_MEAS": 1.0}):
            raw_payloads.append(can_frame_json(can_frame_fields(frame, "rx", k * 20 * MS)))
    reader = RawStatusReader(rebuilt)
    for payload in raw_payloads:
        reader.add(payload)
    # each encode sends VAR_VALUES, then the trigger MOTORS_DATA: one VEHICLE_STATUS per encode, at its stamp
    assert reader.stamps == [0, 20 * MS, 40 * MS, 60 * MS, 80 * MS]
    assert reader.modes == ["MANNED", "MANNED", "MANNED", "UNMANNED", "UNMANNED"]
    assert status_hold_ns(rebuilt) == 3 * 20 * MS  # 3 cycles of MOTORS_DATA's 20 ms (the map's cycle_time_ms)
    builtin_reader = RawStatusReader()
    for payload in raw_payloads:
        builtin_reader.add(payload)
    assert builtin_reader.stamps == []  # 0x201 / 0x202 are no message of the built-in DBC
