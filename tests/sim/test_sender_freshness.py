"""The simulated e-stop unit keeps its sent SecOC freshness across its restarts (`offroad vehicle-sim
--secoc-freshness FILE`, offroad/commands/vehicle_sim.py): it resumes above the stored value by what two
write periods can send, so no value sent before a restart is sent again and a receiver that never restarted
takes its frames at once, while a recording made before the restart stays refused."""

from __future__ import annotations

import json
from argparse import Namespace

import pytest

from can_dbc.secoc import protocol_authenticator
from can_dbc.signal_routes import ProtocolEncoder
from can_dbc.vehicle_protocol import builtin_protocol
from offroad.commands.vehicle_sim import _sender_freshness
from offroad.main import main
from vehicle.can_io.rx_validator import RxReason, RxValidator

MS = 1_000_000
KEY = bytes(range(16))
MARGIN = 40  # ⌈2 × 1 s / 50 ms⌉: ESTOP at 20 Hz, the state written once a second


def _sender(protocol, state_file):
    auth = protocol_authenticator(protocol, KEY, ["ESTOP"])
    persister = _sender_freshness(Namespace(secoc_freshness=state_file), auth, protocol)
    return ProtocolEncoder(protocol, authenticator=auth), auth, persister


def _estop(encoder):
    return encoder.encode("ESTOP", {"ESTOP_ACTIVE": 0, "ESTOP_SOURCE": 0})[0]


def test_a_restarted_sender_continues_above_what_it_sent(tmp_path):
    protocol = builtin_protocol()
    state = tmp_path / "estop_freshness.json"
    rx = RxValidator(protocol, ["ESTOP"], authenticator=protocol_authenticator(protocol, KEY, ["ESTOP"]))
    encoder, auth, persister = _sender(protocol, state)  # no file: a first start, from zero
    before = [_estop(encoder) for _ in range(10)]
    assert [rx.accept(f, i * 50 * MS).ok for i, f in enumerate(before)] == [True] * 10
    persister.close()  # a clean stop writes the last sent value
    assert json.loads(state.read_text())["freshness"] == {"ESTOP": 10}  # ten frames sent: 1 … 10

    encoder, auth, persister = _sender(protocol, state)  # the restart, 3 s later (longer than ESTOP's timeout,
    first = _estop(encoder)  # so the receiver takes the unit's E2E counter from zero again)
    assert auth.sent_freshness() == {"ESTOP": 10 + MARGIN + 1}  # resumed at 10 + 40, the next frame 51
    assert rx.accept(first, 3_450 * MS).ok  # the receiver that never restarted: 51 > 10, within its search
    assert rx.accept(before[-1], 3_500 * MS).reason is RxReason.AUTH_FAILED  # value 10 played back: refused
    persister.close()
    assert json.loads(state.read_text())["freshness"] == {"ESTOP": 51}


def test_without_the_file_a_restarted_sender_repeats_its_values_and_is_refused(tmp_path):
    """The peer of the test above: no --secoc-freshness, the restarted unit starts from zero again."""
    protocol = builtin_protocol()
    rx = RxValidator(protocol, ["ESTOP"], authenticator=protocol_authenticator(protocol, KEY, ["ESTOP"]))
    encoder = ProtocolEncoder(protocol, authenticator=protocol_authenticator(protocol, KEY, ["ESTOP"]))
    assert all(rx.accept(_estop(encoder), i * 50 * MS).ok for i in range(10))
    restarted = ProtocolEncoder(protocol, authenticator=protocol_authenticator(protocol, KEY, ["ESTOP"]))
    assert rx.accept(_estop(restarted), 3_450 * MS).reason is RxReason.AUTH_FAILED  # value 1 again, ≤ 10


def test_the_option_needs_the_key(tmp_path, capsys):
    code = main(["vehicle-sim", "--duration", "1", "--secoc-freshness", str(tmp_path / "f.json")])
    assert code == 2
    assert "--secoc-freshness needs --secoc-key" in capsys.readouterr().err


def test_a_corrupt_state_file_is_refused_by_name(tmp_path):
    protocol = builtin_protocol()
    state = tmp_path / "estop_freshness.json"
    state.write_text("{not json")
    with pytest.raises(ValueError, match="estop_freshness.json"):
        _sender(protocol, state)
