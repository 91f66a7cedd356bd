"""A runtime-log writer to be killed: ``python -m tests.logging.writer_process DIR``.

Writes CAN frames (the data bytes hold the frame number) as fast as a 10 µs pause allows, and prints
``written <n>`` to stdout each time more messages reach disk (RuntimeLogStats.written counts messages
in committed chunks), so the killing test knows a lower bound of what the file must hold.
"""

from __future__ import annotations

import sys
import time

import can

from vehicle.logging.runtime_log import RuntimeLog

CHUNK_BYTES = 4096


def main(directory: str) -> None:
    log = RuntimeLog(directory, prefix="killed", chunk_size=CHUNK_BYTES, flush_period_s=10.0, fsync=False)
    reported = 0
    i = 0
    while True:
        msg = can.Message(arbitration_id=0x120, is_extended_id=False, data=i.to_bytes(8, "little"), channel="can0")
        log.write_can_frame(msg, "tx", 1_000_000_000 + i * 1_000_000)  # 1 ms apart in log time
        i += 1
        if i % 50 == 0:
            time.sleep(0.001)  # keep the queue from overflowing: every accepted frame should reach disk
            written = log.stats().written
            if written > reported:
                reported = written
                print(f"written {written}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1])
