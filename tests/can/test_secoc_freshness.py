"""The SecOC receiver's freshness kept across restarts (vehicle/can_io/secoc_freshness.py): a frame recorded before
a restart and played back after it is refused, on a python-can virtual bus through the real validator; the state
file's contents and the margin's arithmetic; a file that does not read refuses the start, naming it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zlib
from pathlib import Path

import can
import pytest

from can_dbc.secoc import SecOcError, protocol_authenticator
from can_dbc.signal_routes import ProtocolEncoder
from can_dbc.vehicle_protocol import builtin_protocol
from vehicle.can_io.rx_validator import RxReason, RxValidator
from vehicle.can_io.secoc_freshness import (
    FreshnessPersister,
    freshness_text,
    read_freshness,
    required_margin,
    resume_configured,
    resume_from_file,
    write_freshness,
)
from vehicle.runtime.runtime_config import CanConfig

MS = 1_000_000
KEY = bytes(range(16))
SPACING_NS = 200 * MS  # frames judged 200 ms apart: beyond the 150 ms between two synchronisation searches


@pytest.fixture
def protocol():
    return builtin_protocol()


def _receiver(protocol):
    return RxValidator(protocol, ["ESTOP"], authenticator=protocol_authenticator(protocol, KEY, ["ESTOP"]))


def _send(sender, bus):
    bus.send(sender.encode("ESTOP", {"ESTOP_ACTIVE": 0, "ESTOP_SOURCE": 0})[0])


def _judge(bus, rx, now_ns):
    msg = bus.recv(timeout=1.0)
    assert msg is not None
    return rx.accept(msg, now_ns)


def test_a_frame_recorded_before_a_restart_is_refused_after_it(protocol, virtual_bus, tmp_path):
    state = tmp_path / "secoc_freshness.json"
    sender_bus, receiver_bus, recorder = virtual_bus(), virtual_bus(), virtual_bus()
    sender = ProtocolEncoder(protocol, authenticator=protocol_authenticator(protocol, KEY, ["ESTOP"]))
    rx = _receiver(protocol)
    persister = FreshnessPersister(rx.authenticator, state, write_period_s=3600)  # written when the test says
    now = 0
    for _ in range(10):  # freshness 1 … 10
        _send(sender, sender_bus)
        assert _judge(receiver_bus, rx, now).ok
        now += 50 * MS
    assert persister.write_if_changed() and read_freshness(state) == {"ESTOP": 10}  # the last periodic write
    for _ in range(5):  # 11 … 15: accepted after the last write
        _send(sender, sender_bus)
        assert _judge(receiver_bus, rx, now).ok
        now += 50 * MS
    recorded = [recorder.recv(timeout=1.0) for _ in range(15)]  # a node on the bus that kept every frame
    persister.abandon()  # the controller is killed: no last write, the file holds 10
    assert read_freshness(state) == {"ESTOP": 10}

    restarted = _receiver(protocol)
    words = resume_from_file(restarted.authenticator, state, margin=8)
    assert words == f"SecOC freshness resumed from {state} (+8): ESTOP above 18"  # 10 + 8
    receiver_bus2 = virtual_bus()
    now = 0
    for frame in recorded:  # played back after the restart, one by one: each its own search above 18
        recorder.send(frame)
        result = _judge(receiver_bus2, restarted, now)
        assert result.reason is RxReason.AUTH_FAILED
        now += SPACING_NS
    assert restarted.authenticator.verified == 0 and restarted.authenticator.refused == 15
    # the genuine sender goes on from 16: 16, 17, 18 lie within the margin and are refused, 19 is accepted —
    # 8 − (15 − 10) = 3 genuine frames refused, the price of a restart quicker than the margin
    verdicts = []
    for _ in range(5):
        _send(sender, sender_bus)
        verdicts.append(_judge(receiver_bus2, restarted, now).ok)
        now += SPACING_NS
    assert verdicts == [False, False, False, True, True]
    assert restarted.authenticator.accepted_freshness() == {"ESTOP": 20}

    # the peer: a receiver started without the state file takes the last recorded frame (15) as genuine
    fresh, fresh_bus = _receiver(protocol), virtual_bus()
    recorder.send(recorded[-1])
    assert _judge(fresh_bus, fresh, 0).ok


def test_the_state_file_holds_each_messages_last_accepted_value_and_its_crc(tmp_path):
    path = tmp_path / "state.json"
    write_freshness(path, {"OPERATOR_REQUEST": 7, "ESTOP": 65_541})
    state = json.loads(path.read_text())
    # sorted by name; the CRC-32 of the canonical JSON of the values
    assert state == {"format": "offroad-pilot/secoc-freshness", "version": 1,
                     "freshness": {"ESTOP": 65_541, "OPERATOR_REQUEST": 7},
                     "crc32": zlib.crc32(b'{"ESTOP":65541,"OPERATOR_REQUEST":7}')}
    assert read_freshness(path) == {"ESTOP": 65_541, "OPERATOR_REQUEST": 7}
    assert not list(tmp_path.glob("*.tmp*")) and sorted(p.name for p in tmp_path.iterdir()) == ["state.json"]
    assert read_freshness(tmp_path / "none.json") is None  # no file: a first start


def test_the_persister_writes_only_what_changed_and_the_last_values_at_a_clean_stop(protocol, tmp_path):
    path = tmp_path / "state.json"
    sender = ProtocolEncoder(protocol, authenticator=protocol_authenticator(protocol, KEY, ["ESTOP"]))
    rx = _receiver(protocol)
    persister = FreshnessPersister(rx.authenticator, path, write_period_s=3600)
    assert not persister.write_if_changed() and not path.exists()  # nothing accepted yet: nothing to write
    assert rx.accept(sender.encode("ESTOP", {"ESTOP_ACTIVE": 0, "ESTOP_SOURCE": 0})[0], 0).ok
    assert persister.write_if_changed() and not persister.write_if_changed()  # written once, then unchanged
    assert rx.accept(sender.encode("ESTOP", {"ESTOP_ACTIVE": 0, "ESTOP_SOURCE": 0})[0], 50 * MS).ok
    persister.close()  # the clean stop writes freshness 2
    assert read_freshness(path) == {"ESTOP": 2} and persister.writes == 2 and persister.failures == 0


def test_a_write_that_fails_is_counted_and_named_and_the_loop_goes_on(protocol, tmp_path):
    rx = _receiver(protocol)
    sender = ProtocolEncoder(protocol, authenticator=protocol_authenticator(protocol, KEY, ["ESTOP"]))
    blocked = tmp_path / "state.json"
    blocked.mkdir()  # a directory where the file should be: the rename over it fails
    persister = FreshnessPersister(rx.authenticator, blocked, write_period_s=3600)
    assert rx.accept(sender.encode("ESTOP", {"ESTOP_ACTIVE": 0, "ESTOP_SOURCE": 0})[0], 0).ok
    assert not persister.write_if_changed()
    persister.abandon()
    assert persister.failures == 1 and persister.last_error.startswith(f"{blocked}: cannot write")


def test_the_margin_covers_two_write_periods_of_the_fastest_message(protocol, tmp_path):
    # ESTOP every 50 ms, OPERATOR_REQUEST every 100 ms, written every 1 s: ⌈2 × 1 s / 50 ms⌉ = 40
    assert required_margin(1.0, {"ESTOP": 50 * MS, "OPERATOR_REQUEST": 100 * MS}) == 40
    assert required_margin(0.25, {"OPERATOR_REQUEST": 100 * MS}) == 5  # ⌈2 × 0.25 / 0.1⌉
    auth = protocol_authenticator(protocol, KEY, ["ESTOP", "OPERATOR_REQUEST"])
    config = CanConfig(secoc_freshness_file=tmp_path / "state.json", secoc_freshness_margin=39)
    with pytest.raises(SecOcError, match=r"secoc_freshness_margin 39 is below the 40 values ESTOP \(every 50 ms\)"):
        resume_configured(auth, config, protocol.cycle_ns)
    write_freshness(tmp_path / "state.json", {"ESTOP": 1000, "OPERATOR_REQUEST": 5})
    words = resume_configured(auth, config.model_copy(update={"secoc_freshness_margin": 40}), protocol.cycle_ns)
    assert words.endswith("ESTOP above 1040, OPERATOR_REQUEST above 45")  # each + 40
    assert auth.accepted_freshness() == {"ESTOP": 1040, "OPERATOR_REQUEST": 45}


def test_a_message_missing_from_the_file_synchronises_from_zero(protocol, tmp_path):
    write_freshness(tmp_path / "state.json", {"ESTOP": 3, "GONE": 9})  # GONE: a message no longer authenticated
    auth = protocol_authenticator(protocol, KEY, ["ESTOP", "OPERATOR_REQUEST"])
    words = resume_from_file(auth, tmp_path / "state.json", margin=64)
    assert words.endswith("ESTOP above 67; OPERATOR_REQUEST not in it: synchronised from zero")  # 3 + 64
    assert auth.accepted_freshness() == {"ESTOP": 67}
    first = protocol_authenticator(protocol, KEY, ["ESTOP"])
    assert "no state file" in resume_from_file(first, tmp_path / "none.json", margin=64)


def _corruptions(path: Path):
    good = freshness_text({"ESTOP": 1234})
    yield "not JSON", lambda: path.write_text(good[:-10])
    yield "does not match", lambda: path.write_text(good.replace("1234", "1235"))  # one digit: the CRC catches it
    yield "not a offroad-pilot/secoc-freshness file", lambda: path.write_text('{"ESTOP": 1234}')
    yield "version 2", lambda: path.write_text(good.replace('"version": 1', '"version": 2'))
    yield "is not a freshness value", lambda: path.write_text(
        json.dumps({"format": "offroad-pilot/secoc-freshness", "version": 1, "freshness": {"ESTOP": -1},
                    "crc32": zlib.crc32(b'{"ESTOP":-1}')}))
    yield "cannot read it", lambda: path.mkdir()


@pytest.mark.parametrize("case", range(6))
def test_a_state_file_that_does_not_read_is_refused_naming_it(protocol, tmp_path, case):
    path = tmp_path / "state.json"
    words, make = list(_corruptions(path))[case]
    make()
    auth = protocol_authenticator(protocol, KEY, ["ESTOP"])
    with pytest.raises(SecOcError) as err:
        resume_from_file(auth, path, margin=64)
    assert str(err.value).startswith(f"{path}: the SecOC freshness state does not read") and words in str(err.value)
    assert "remove it to start without it" in str(err.value)
    assert auth.accepted_freshness() == {}  # nothing resumed


def test_offroad_run_refuses_a_corrupt_state_file_with_exit_2_and_says_a_first_start(tmp_path):
    key = tmp_path / "secoc.key"
    key.write_text(KEY.hex() + "\n")
    os.chmod(key, 0o600)
    (tmp_path / "route.csv").write_text("lat,lon\n48.0000,11.0000\n48.0005,11.0005\n48.0010,11.0010\n")
    state = tmp_path / "state.json"
    (tmp_path / "c.toml").write_text(
        f'[can]\ninterface = "virtual"\nchannel = "vcan-secoc-freshness"\nsecoc_key_file = "{key}"\n'
        f'secoc_freshness_file = "{state}"\n\n[route]\nfile = "{tmp_path}/route.csv"\n\n[planner]\nkind = "route"\n\n'
        f'[log]\ndirectory = "{tmp_path}/logs"\n')
    offroad = str(Path(sys.executable).with_name("offroad"))
    argv = [offroad, "run", "--config", str(tmp_path / "c.toml"), "--duration", "0.3"]
    state.write_text("{ not json")
    r = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert f"{state}: the SecOC freshness state does not read (not JSON" in r.stderr
    state.unlink()  # the operator removes it: a first start, said in the journal
    r = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert f"SecOC freshness: no state file {state} — a first start" in r.stdout
