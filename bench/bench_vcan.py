"""Frame latency between two processes over a SocketCAN vcan link (run where the kernel has vcan: inside the
user-mode Linux guest, ``offroad vcan-guest -- python bench/bench_vcan.py``, or on a host with vcan0).

One process sends ``--frames`` frames at 100 Hz on ``--channel``, each carrying its send time
(``time.monotonic_ns``, one clock for both processes); the other receives them with the controller's own
receive thread (vehicle/can_io/receiver.py) and prints the latency (arrival stamp − send time) p50 / p99 /
max, frames lost, and the bus load those frames would put on a 500 kbit/s bus.
"""

from __future__ import annotations

import argparse
import struct
import subprocess
import sys
import time

import numpy as np

FRAME_BITS_WORST = 135  # an 8-byte standard frame with worst-case bit stuffing (can_dbc/bus_load.py)


def send(channel: str, frames: int, period_s: float) -> None:
    import can

    bus = can.Bus(interface="socketcan", channel=channel)
    time.sleep(0.5)  # the receiver's socket is bound before this process starts
    next_t = time.monotonic()
    for k in range(frames):
        bus.send(can.Message(arbitration_id=0x100, data=struct.pack("<Q", time.monotonic_ns()), is_extended_id=False))
        next_t += period_s
        time.sleep(max(0.0, next_t - time.monotonic()))
    bus.shutdown()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--channel", default="vcan0")
    ap.add_argument("--frames", type=int, default=2000)
    ap.add_argument("--rate-hz", type=float, default=100.0)
    ap.add_argument("--send", action="store_true", help=argparse.SUPPRESS)  # the sending process
    args = ap.parse_args()
    if args.send:
        send(args.channel, args.frames, 1.0 / args.rate_hz)
        return
    import can

    from vehicle.can_io.receiver import CanReceiveThread

    bus = can.Bus(interface="socketcan", channel=args.channel)
    with CanReceiveThread(bus) as receiver:  # a second process (no multiprocessing: the guest has no /dev/shm)
        subprocess.run([sys.executable, __file__, "--send", "--channel", args.channel, "--frames", str(args.frames),
                        "--rate-hz", str(args.rate_hz)], check=True)
        time.sleep(0.5)
        got = receiver.drain_stamped()
    bus.shutdown()
    latency_us = np.array([(stamp - struct.unpack("<Q", bytes(m.data))[0]) / 1e3 for stamp, m in got])
    print(f"{args.frames} frames at {args.rate_hz:.0f} Hz over {args.channel}, two processes: latency p50 "
          f"{np.percentile(latency_us, 50):.0f} µs, p99 {np.percentile(latency_us, 99):.0f} µs, max "
          f"{latency_us.max():.0f} µs; {args.frames - len(got)} lost")
    print(f"bus load of {args.rate_hz:.0f} frames/s: {100 * args.rate_hz * FRAME_BITS_WORST / 500_000:.2f} % of "
          f"500 kbit/s (worst-case stuffing)")


if __name__ == "__main__":
    main()
