"""The vehicle's CAN protocol is recorded in the run's log (/config/can_protocol), so its raw frames can be
decoded later without the vehicle's files: the DBC text with its SHA-256, the signal map, the routes."""

import hashlib
import json
from pathlib import Path

import cantools
from mcap.reader import make_reader

from can_dbc.vehicle_protocol import controller_limits_from, load_protocol
from vehicle.logging.runtime_log import RuntimeLog
from vehicle.runtime.log_records import write_can_protocol

DATA = Path(__file__).resolve().parents[1] / "data"
BODY = DATA / "third_party" / "opendbc" / "comma_body.dbc"


def test_the_log_holds_the_dbc_and_the_map_to_decode_its_frames(tmp_path):
    protocol = load_protocol([BODY, "builtin"], DATA / "vehicle_protocols" / "comma_body.toml",
                             controller_limits_from(8.0))
    with RuntimeLog(tmp_path, prefix="proto", fsync=False) as log:
        write_can_protocol(log, protocol, 1_000)
        files = log.files
    with open(files[0], "rb") as fh:
        (_, channel, message), = make_reader(fh).iter_messages(topics=["/config/can_protocol"])
    record = json.loads(message.data)
    body, builtin = record["dbc"]
    assert builtin == {"file": "builtin", "sha256": "", "text": ""}
    assert body["sha256"] == hashlib.sha256(BODY.read_bytes()).hexdigest()
    # the recorded text alone decodes a TORQUE_CMD frame: 0x7B = 123 in TORQUE_L's big-endian 16 bits
    db = cantools.database.load_string(body["text"], database_format="dbc", strict=False)
    assert db.decode_message(0x250, bytes([0, 0x7B, 0, 0, 0, 0]))["TORQUE_L"] == 123
    assert record["signal_map"]["vehicle_messages"]["TORQUE_CMD"]["protection"]["scheme"] == "comma_body"
    assert record["routes"][0].startswith("TRACK_SPEED_CMD -> TORQUE_CMD") and record["identity"] is False
