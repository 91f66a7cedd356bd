"""CAN codec cost and bus load.

Part 1: µs per frame to encode + decode with our ``CanPacker`` / ``CanParser`` (range checks,
COUNTER, CRC-8, CRC check) and, in the same run on the same values, cantools' plain
``Database.encode_message`` / ``decode_message`` (the peer: no E2E, no range check on decode);
plus ``RxValidator.accept`` (parser + counter check). Part 2: worst-case bus load at the DBC's
bit rate from the cycle times (target ≤ 30 %).

    python bench/bench_can.py [--frames 20000] [--seed 0]
"""

from __future__ import annotations

import argparse
import random
import statistics
import time

from can_dbc.bus_load import bus_load_fraction, message_loads
from can_dbc.database import bus_baudrate_bps, load_database
from can_dbc.packer import CanPacker, message_specs
from can_dbc.parser import CanParser
from vehicle.can_io.rx_validator import RxValidator

LOAD_TARGET = 0.30


def random_values(spec, rng: random.Random) -> dict:
    """Random in-range physical values of every payload signal (choices from the value table)."""
    out = {}
    for s in spec.payload:
        if s.choices is not None:
            out[s.name] = rng.choice(sorted(s.choices))
        else:
            raw = rng.randint(s.raw_min, s.raw_max)
            out[s.name] = s.signal.conversion.raw_to_scaled(raw, decode_choices=False)
    return out


def pct(samples_ns: list[int], q: float) -> float:
    s = sorted(samples_ns)
    return s[min(len(s) - 1, int(q * len(s)))] / 1000.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=20000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = random.Random(args.seed)
    db = load_database()
    specs = list(message_specs(db, None).values())
    work = [(sp.name, random_values(sp, rng)) for sp in (rng.choice(specs) for _ in range(args.frames))]
    packer, parser = CanPacker(db), CanParser(db)
    rx = RxValidator(db, [m.name for m in db.messages])
    clock = time.perf_counter_ns

    ours, peer, accept = [], [], []
    bad = 0
    for name, values in work:
        t0 = clock()
        msg = packer.pack(name, values)
        r = parser.decode(msg)
        t1 = clock()
        ours.append(t1 - t0)
        bad += not r.ok
        # The peer encodes the same signals (COUNTER/CRC given as plain values) and decodes them.
        t0 = clock()
        data = db.encode_message(name, dict(values, COUNTER=0, CRC=0))
        db.decode_message(msg.arbitration_id, data)
        t1 = clock()
        peer.append(t1 - t0)
        t0 = clock()
        rx.accept(msg, t0)
        accept.append(clock() - t0)
    if bad:
        raise SystemExit(f"{bad} of our own frames failed to decode")

    print(f"codec, {args.frames} frames of random in-range values over all {len(specs)} messages (µs per frame)")
    print(f"{'':38s} {'p50':>7s} {'p99':>7s} {'mean':>7s}")
    rows = [("ours: pack + decode (E2E, ranges)", ours), ("cantools: encode_message + decode_message", peer),
            ("ours: RxValidator.accept (decode + seq)", accept)]
    for label, s in rows:
        print(f"{label:38s} {pct(s, 0.5):7.1f} {pct(s, 0.99):7.1f} {statistics.fmean(s) / 1000:7.1f}")
    print(f"ratio ours / cantools (p50): {pct(ours, 0.5) / pct(peer, 0.5):.2f}")

    mapped_rows(args.frames, rng)

    baud = bus_baudrate_bps(db)
    print(f"\nbus load at {baud / 1000:.0f} kbit/s, worst-case stuffed frames")
    print(f"{'id':>6s} {'message':22s} {'frames/s':>9s} {'bits':>5s} {'bit/s':>8s} {'load %':>7s}")
    for m in message_loads(db):
        print(f"0x{m.frame_id:03X} {m.name:22s} {m.frames_per_s:9.0f} {m.frame_bits:5d} {m.bits_per_s:8.0f} "
              f"{100 * m.bits_per_s / baud:7.2f}")
    total = bus_load_fraction(db)
    frames = sum(m.frames_per_s for m in message_loads(db))
    verdict = "OK" if total <= LOAD_TARGET else "OVER TARGET"
    print(f"{'':6s} {'total':22s} {frames:9.0f} {'':5s} {total * baud:8.0f} {100 * total:7.2f}  "
          f"(target <= {100 * LOAD_TARGET:.0f} %: {verdict})")


def mapped_rows(frames: int, rng: random.Random) -> None:
    """The same per frame through a vehicle's own protocol (opendbc's comma body DBC and its signal map,
    tests/data/): the controller's TRACK_SPEED_CMD onto TORQUE_CMD (comma_body checksum) and read back on the
    vehicle's side; the vehicle's VEHICLE_STATUS (MOTORS_DATA + VAR_VALUES) read by the controller's receiver."""
    from pathlib import Path

    from can_dbc.signal_routes import ProtocolEncoder
    from can_dbc.vehicle_protocol import builtin_protocol, controller_limits_from, load_protocol

    data = Path(__file__).resolve().parents[1] / "tests" / "data"
    body = load_protocol([data / "third_party" / "opendbc" / "comma_body.dbc", "builtin"],
                         data / "vehicle_protocols" / "comma_body.toml", controller_limits_from(30 / 3.6))
    print(f"\nthrough the signal map, {frames} commands and statuses (µs per controller message)")
    print(f"{'':38s} {'p50':>7s} {'p99':>7s} {'mean':>7s}")
    clock = time.perf_counter_ns
    for label, protocol in (("built-in (identity)", builtin_protocol()), ("comma body (mapped)", body)):
        enc, vehicle = ProtocolEncoder(protocol), ProtocolEncoder(protocol, clip=True)
        ecu_rx, rx = RxValidator(protocol, ["TRACK_SPEED_CMD"]), RxValidator(protocol, ["VEHICLE_STATUS"])
        send, receive = [], []
        for k in range(frames):
            left, right = rng.uniform(-8, 8), rng.uniform(-8, 8)
            t0 = clock()
            for f in enc.encode("TRACK_SPEED_CMD", {"LEFT_SPEED_CMD": left, "RIGHT_SPEED_CMD": right, "ENABLE": 1}):
                ecu_rx.accept(f, k * 10_000_000)
            send.append(clock() - t0)
            status = vehicle.encode("VEHICLE_STATUS", {"DRIVE_MODE": 1, "VEHICLE_FAULTS": 0, "LEFT_SPEED_MEAS": left,
                                                       "RIGHT_SPEED_MEAS": right})
            t0 = clock()
            for f in status:
                rx.accept(f, k * 10_000_000)
            receive.append(clock() - t0)
        if rx.rejections or ecu_rx.rejections:
            raise SystemExit(f"{label}: rejections {dict(rx.rejections)} {dict(ecu_rx.rejections)}")
        for what, s in (("command: encode + vehicle accept", send), ("status: controller accept", receive)):
            name = f"{label} {what}"
            print(f"{name:38s} {pct(s, 0.5):7.1f} {pct(s, 0.99):7.1f} {statistics.fmean(s) / 1000:7.1f}")


if __name__ == "__main__":
    main()
