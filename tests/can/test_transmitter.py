"""CanTransmitter: only the controller's allow-listed ids ever reach the bus; bus errors are counted."""

import can
import pytest

from can_dbc.packer import CanPacker
from vehicle.can_io.transmitter import CanTransmitter, allowed_ids_for_sender


def drain(bus: can.BusABC) -> list[can.Message]:
    """Everything waiting on ``bus`` (the virtual bus delivers synchronously inside send)."""
    out = []
    while (msg := bus.recv(timeout=0)) is not None:
        out.append(msg)
    return out


def test_allowed_ids_from_the_dbc(db):
    assert allowed_ids_for_sender(db) == {0x100, 0x101}  # TRACK_SPEED_CMD, CONTROLLER_HEARTBEAT
    assert allowed_ids_for_sender(db, "ESTOP_UNIT") == {0x080}
    assert allowed_ids_for_sender(db, "OPERATOR_PANEL") == {0x088}
    assert allowed_ids_for_sender(db, "VEHICLE_ECU") == {0x200, 0x210, 0x211, 0x220, 0x230, 0x231, 0x232, 0x233}
    with pytest.raises(ValueError, match="unknown DBC node 'PLANNER'; nodes: CONTROLLER, ESTOP_UNIT, OPERATOR_PANEL, VEHICLE_ECU"):
        allowed_ids_for_sender(db, "PLANNER")


def test_every_11_bit_id_only_the_allow_listed_reach_the_bus(db, virtual_bus):
    tx_bus, listener = virtual_bus(), virtual_bus()
    tx = CanTransmitter(tx_bus, allowed_ids_for_sender(db))
    results = {i: tx.send(can.Message(arbitration_id=i, data=bytes(8), is_extended_id=False)) for i in range(0x800)}
    seen = [m.arbitration_id for m in drain(listener)]
    assert seen == [0x100, 0x101]  # in send order, each once
    assert {i for i, ok in results.items() if ok} == {0x100, 0x101}
    assert tx.refused == 2046 and tx.sent == 2  # 2048 ids − 2 allowed
    assert tx.refused_ids[0x080] == 1 and 0x100 not in tx.refused_ids
    assert tx_bus._periodic_tasks == []  # nothing was ever scheduled on the kernel's / library's cyclic send


def test_extended_remote_and_error_frames_are_refused(db, virtual_bus):
    tx_bus, listener = virtual_bus(), virtual_bus()
    tx = CanTransmitter(tx_bus, allowed_ids_for_sender(db))
    assert not tx.send(can.Message(arbitration_id=0x100, data=bytes(8), is_extended_id=True))  # 29-bit 0x100
    assert not tx.send(can.Message(arbitration_id=0x100, is_remote_frame=True, dlc=8, is_extended_id=False))
    assert not tx.send(can.Message(arbitration_id=0x100, is_error_frame=True, is_extended_id=False))
    assert tx.refused == 3 and drain(listener) == []


def test_packed_command_goes_out_unchanged(db, virtual_bus):
    tx_bus, listener = virtual_bus(), virtual_bus()
    tx = CanTransmitter(tx_bus, allowed_ids_for_sender(db))
    msg = CanPacker(db).pack("TRACK_SPEED_CMD", {"LEFT_SPEED_CMD": 0.5, "RIGHT_SPEED_CMD": 0.5, "ENABLE": 1})
    assert tx.send(msg)
    (got,) = drain(listener)
    assert got.arbitration_id == 0x100 and bytes(got.data) == bytes(msg.data)


def test_bus_errors_are_counted_not_raised(db, virtual_bus):
    # A receiver whose queue holds 2 frames: the 3rd send cannot be delivered (a full transmit path).
    tx_bus, _listener = virtual_bus(), virtual_bus(rx_queue_size=2)
    tx = CanTransmitter(tx_bus, {0x101}, send_timeout_s=0.0)
    sends = [tx.send(can.Message(arbitration_id=0x101, data=bytes(8), is_extended_id=False)) for _ in range(3)]
    assert sends == [True, True, False]
    assert (tx.sent, tx.bus_errors, tx.refused) == (2, 1, 0)
    assert "Could not send" in tx.last_error
    tx_bus.shutdown()  # a closed interface: also a CanError, also counted
    assert not tx.send(can.Message(arbitration_id=0x101, data=bytes(8), is_extended_id=False))
    assert tx.bus_errors == 2 and "closed bus" in tx.last_error


@pytest.mark.parametrize(("ids", "match"), [([0x800], "11-bit"), ([-1], "11-bit"), (["0x100"], "11-bit")])
def test_bad_allow_list(virtual_bus, ids, match):
    with pytest.raises(ValueError, match=match):
        CanTransmitter(virtual_bus(), ids)
