"""Authenticated safety messages (can_dbc/secoc.py): signed by the packer, verified by the receiver — a frame
without the key, a changed payload with its CRC made good, a recorded frame played back, and the wrong key are
refused; the freshness value survives the truncation's wrap and a sender that has been running for long; a
search for synchronisation is paid at most once per interval; a key file is refused by name."""

from __future__ import annotations

import os

import pytest

from can_dbc.packer import CanPacker
from can_dbc.secoc import SYNC_EPOCHS, SecOcError, load_key, protocol_authenticator
from can_dbc.signal_routes import ProtocolEncoder
from can_dbc.vehicle_protocol import builtin_protocol
from vehicle.can_io.rx_validator import RxReason, RxValidator

MS = 1_000_000
KEY = bytes(range(16))
INACTIVE = {"ESTOP_ACTIVE": 0, "ESTOP_SOURCE": 0}


@pytest.fixture
def protocol():
    return builtin_protocol()


def _pair(protocol, key=KEY, receiver_key=KEY):
    sender = ProtocolEncoder(protocol, authenticator=protocol_authenticator(protocol, key, ["ESTOP"]))
    rx = RxValidator(protocol, ["ESTOP"], authenticator=protocol_authenticator(protocol, receiver_key, ["ESTOP"]))
    return sender, rx


def _estop(sender, active=0):
    return sender.encode("ESTOP", {"ESTOP_ACTIVE": active, "ESTOP_SOURCE": 2 if active else 0})[0]


def test_signed_frames_verify_and_unsigned_or_wrongly_keyed_ones_do_not(protocol):
    sender, rx = _pair(protocol)
    results = [rx.accept(_estop(sender), i * 50 * MS) for i in range(5)]
    assert all(r.ok for r in results) and rx.authenticator.verified == 5
    assert _estop(sender).data[1:3] == (6).to_bytes(2, "little")  # FRESHNESS: the sixth frame's value, bits 8–23
    unsigned = ProtocolEncoder(protocol)  # a node without the key: MAC and FRESHNESS sent as 0, CRC valid
    assert rx.accept(unsigned.encode("ESTOP", INACTIVE)[0], 300 * MS).reason is RxReason.AUTH_FAILED
    other, rx2 = _pair(protocol, key=bytes(16))  # signed with another key
    assert rx2.accept(_estop(other), 0).reason is RxReason.AUTH_FAILED


def test_a_payload_changed_and_its_crc_made_good_is_refused(protocol):
    sender, rx = _pair(protocol)
    assert rx.accept(_estop(sender, active=1), 0).ok
    frame = _estop(sender, active=1)
    data = bytearray(frame.data)
    data[0] &= ~0x01  # ESTOP_ACTIVE 1 -> 0: suppressing the e-stop
    layout = protocol.vehicle_specs["ESTOP"].layout
    layout.seal(0x080, data)  # the CRC is no secret: its algorithm is in the DBC
    frame.data = data
    assert rx.accept(frame, 50 * MS).reason is RxReason.AUTH_FAILED
    assert rx.latest("ESTOP")[0]["ESTOP_ACTIVE"] == 1  # the genuine frame's value holds


def test_a_recorded_frame_played_back_is_refused(protocol):
    sender, rx = _pair(protocol)
    recorded = _estop(sender)
    assert rx.accept(recorded, 0).ok
    assert rx.accept(_estop(sender), 50 * MS).ok
    # its freshness 1 is behind the last accepted 2: rebuilt as the next value above 2 with low bits 1 (65537),
    # whose MAC it does not carry
    assert rx.accept(recorded, 100 * MS).reason is RxReason.AUTH_FAILED


def test_the_freshness_survives_the_truncations_wrap_and_a_sender_running_for_long(protocol):
    sender, rx = _pair(protocol)
    # a sender that has sent 76 × 65,536 + 65,530 frames before: the receiver's first frame searches the epochs
    start = 76 * 65_536 + 65_530
    sender.packer.authenticator.start_freshness("ESTOP", start)
    now = 0
    for _ in range(12):  # 65,531 … 65,542 of epoch 76: across the 16-bit wrap into epoch 77
        assert rx.accept(_estop(sender), now).ok
        now += 50 * MS
    assert rx.authenticator._accepted["ESTOP"] == start + 12


def test_a_search_for_synchronisation_is_paid_at_most_once_per_interval(protocol):
    sender, rx = _pair(protocol)
    auth = rx.authenticator
    assert auth.sync_interval_ns == 150 * MS  # 3 × ESTOP's 50 ms cycle
    forger = ProtocolEncoder(protocol)
    assert rx.accept(forger.encode("ESTOP", INACTIVE)[0], 0).reason is RxReason.AUTH_FAILED  # a search: 256 MACs
    # within the interval a frame is refused without one — the genuine one too; after it, it synchronises
    assert rx.accept(_estop(sender), 50 * MS).reason is RxReason.AUTH_FAILED
    assert rx.accept(_estop(sender), 150 * MS).ok
    assert auth.refused == 2 and auth.verified == 1 and SYNC_EPOCHS == 256


def test_an_unauthenticated_receiver_reads_the_signed_frames_as_before(protocol):
    sender, _ = _pair(protocol)
    plain = RxValidator(protocol, ["ESTOP"])
    assert plain.accept(_estop(sender), 0).ok  # FRESHNESS and MAC are end-to-end fields: not payload


def test_a_message_without_the_fields_cannot_be_authenticated(protocol):
    with pytest.raises(SecOcError, match="VEHICLE_STATUS: cannot be authenticated"):
        protocol_authenticator(protocol, KEY, ["VEHICLE_STATUS"])
    with pytest.raises(SecOcError, match="NOPE is not a message"):
        protocol_authenticator(protocol, KEY, ["NOPE"])
    assert CanPacker(None, specs=protocol.vehicle_specs).pack("ESTOP", INACTIVE).data[1:6] == bytes(5)  # unsigned


@pytest.mark.parametrize(("text", "mode", "words"), [
    (None, 0o600, "no such key file"),
    ("00" * 16, 0o644, r"readable or writable by others \(mode 644\)"),
    ("zz" * 16, 0o600, "32 hexadecimal characters"),
    ("00" * 8, 0o600, "got 16"),
])
def test_a_key_file_is_refused_by_name(tmp_path, text, mode, words):
    path = tmp_path / "secoc.key"
    if text is not None:
        path.write_text(text + "\n")
        os.chmod(path, mode)
    with pytest.raises(SecOcError, match=words) as err:
        load_key(path)
    assert str(path) in str(err.value)


def test_a_good_key_file_loads(tmp_path):
    path = tmp_path / "secoc.key"
    path.write_text(KEY.hex().upper() + "\n")
    os.chmod(path, 0o640)
    assert load_key(path) == KEY


def test_offroad_run_and_vehicle_sim_refuse_a_key_file_others_may_read(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    offroad = str(Path(sys.executable).with_name("offroad"))
    key = tmp_path / "secoc.key"
    key.write_text(KEY.hex())
    os.chmod(key, 0o644)
    route = tmp_path / "route.csv"
    route.write_text("lat,lon\n50.0,8.0\n50.001,8.0\n")
    cfg = tmp_path / "run.toml"
    cfg.write_text(f'[can]\ninterface = "virtual"\nchannel = "secoc-refused"\nsecoc_key_file = "{key}"\n'
                   f'[route]\nfile = "{route}"\n[log]\ndirectory = "{tmp_path / "logs"}"\n')
    for argv in ([offroad, "run", "--config", str(cfg), "--duration", "1"],
                 [offroad, "vehicle-sim", "--world", "kinematic", "--bus", "virtual:secoc-refused", "--duration", "1",
                  "--secoc-key", str(key)]):
        r = subprocess.run(argv, capture_output=True, text=True, timeout=120)
        assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
        assert f"{key}: the key file is readable or writable by others" in r.stderr
    assert not (tmp_path / "logs").exists()  # refused before the log opened
