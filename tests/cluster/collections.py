"""Two collections compared message by message, less what measures this machine rather than the drive."""

from __future__ import annotations

import json
from pathlib import Path

from mcap.reader import make_reader

from offroad.main import main

# Wall-clock fields: how long this process took to plan / build the maps (not the drive), and the name of the
# in-process CAN bus (an object id). Everything else in a log follows from the seeds and the lockstep clock.
WALL_CLOCK_FIELDS = {"/planning/plan": {"plan_ms"}, "/perception/map_info": {"build_ms"}, "/can/rx": {"channel"}}
TINY_SIM = "[terrain]\nextent_m = 100.0\n[lidar]\nazimuth_steps = 256\n"  # 100 m worlds, a 64 x 256 LiDAR


def collect(out: Path, sim: Path, *extra: str) -> dict:
    """`offroad collect` of two 4 s drives (base, ramp) into ``out``; its collection.json."""
    # --minutes 0.1 = 6 s: runs 0 and 1 start at once (nothing recorded yet); after the first 4 s run,
    # 4 s recorded + 4 s expected in flight >= 6 s, so no third run starts
    assert main(["collect", "--scenarios", "base", "ramp", "--minutes", "0.1", "--max-run-time", "4",
                 "--out", str(out), "--config", str(sim), "--jobs", "2", "--no-progress", *extra]) == 0
    return json.loads((out / "collection.json").read_text())


def messages(path: str) -> list[tuple]:
    """(topic, log time, publish time, content) of every message, in file order; JSON content decoded and
    its wall-clock fields dropped, other content as bytes."""
    rows = []
    with open(path, "rb") as f:
        for schema, channel, m in make_reader(f).iter_messages(log_time_order=False):
            content = m.data
            if channel.message_encoding == "json":
                content = json.loads(m.data)
                for key in WALL_CLOCK_FIELDS.get(channel.topic, ()):
                    content.pop(key, None)
            rows.append((channel.topic, m.log_time, m.publish_time, content))
    return rows


def assert_same_collection(a: dict, b: dict) -> None:
    """Same runs (seeds, seconds, decisions) and, per run, the same messages."""
    strip = lambda r: {k: v for k, v in r.items() if k != "files"}  # noqa: E731 (paths differ by --out)
    assert [strip(r) for r in a["runs"]] == [strip(r) for r in b["runs"]]
    assert a["seconds"] == b["seconds"] and a["complete"] and b["complete"]
    for ra, rb in zip(a["runs"], b["runs"]):
        assert len(ra["files"]) == len(rb["files"])
        for fa, fb in zip(ra["files"], rb["files"]):
            ma, mb = messages(fa), messages(fb)
            assert len(ma) > 1000  # 4 s of a drive: CAN at 100+ Hz, maps at 10 Hz, ...
            assert ma == mb
