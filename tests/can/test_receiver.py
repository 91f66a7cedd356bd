"""CanReceiveThread: frames arrive in order, overflow drops the oldest and is counted, errors are counted."""

import itertools
import time

import can
import pytest

from vehicle.can_io.receiver import CanReceiveThread

WAIT_S = 5.0  # generous upper bound for the thread to catch up on a loaded 2-core machine (not a timing assertion)


def wait_until(predicate) -> None:
    deadline = time.monotonic() + WAIT_S
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError("receive thread did not catch up")
        time.sleep(0.001)


def numbered(i: int) -> can.Message:
    return can.Message(arbitration_id=0x200, data=i.to_bytes(4, "little") + bytes(4), is_extended_id=False)


def test_delivers_every_frame_in_order(virtual_bus):
    tx, rx_bus = virtual_bus(), virtual_bus()
    stamps = itertools.count(1000)
    with CanReceiveThread(rx_bus, clock_ns=lambda: next(stamps)) as rx:
        assert rx.drain() == [] and rx.last_rx_ns is None  # nothing before the first frame
        got = []
        for i in range(500):
            tx.send(numbered(i))
            if i % 100 == 0:
                got += rx.drain_stamped()  # drain while sending, as the control loop does
        wait_until(lambda: rx.received == 500)
        got += rx.drain_stamped()
    assert [int.from_bytes(m.data[:4], "little") for _, m in got] == list(range(500))
    assert [s for s, _ in got] == list(range(1000, 1500))  # stamped once each, on arrival, in order
    assert rx.last_rx_ns == 1499 and rx.dropped == 0 and rx.errors == 0
    assert not rx.running


def test_overflow_drops_the_oldest_and_counts(virtual_bus):
    tx, rx_bus = virtual_bus(), virtual_bus()
    with CanReceiveThread(rx_bus, max_queue=5) as rx:
        for i in range(20):
            tx.send(numbered(i))
        wait_until(lambda: rx.received == 20)
        kept = [int.from_bytes(m.data[:4], "little") for m in rx.drain()]
    assert kept == [15, 16, 17, 18, 19]  # the newest 5 of 20
    assert rx.dropped == 15  # 20 − 5


def test_receive_errors_are_counted_and_the_thread_survives(virtual_bus):
    rx_bus = virtual_bus()
    rx = CanReceiveThread(rx_bus).start()
    rx_bus.shutdown()  # recv on a closed bus raises CanOperationError
    wait_until(lambda: rx.errors >= 2)  # it keeps trying (with a 10 ms back-off), it does not die
    assert rx.running and "closed bus" in rx.last_error
    assert rx.stop(timeout_s=2.0) and not rx.running


def test_start_twice_and_bad_queue(virtual_bus):
    rx = CanReceiveThread(virtual_bus())
    assert rx.stop()  # never started: nothing to stop
    rx2 = CanReceiveThread(virtual_bus()).start()
    with pytest.raises(RuntimeError, match="already started"):
        rx2.start()
    assert rx2.stop()
    with pytest.raises(ValueError, match="max_queue must be an integer >= 1"):
        CanReceiveThread(virtual_bus(), max_queue=0)


def test_stop_returns_within_a_recv_timeout(virtual_bus):
    rx = CanReceiveThread(virtual_bus()).start()
    assert rx.stop(timeout_s=2.0)  # the 50 ms recv timeout lets it see the stop request
