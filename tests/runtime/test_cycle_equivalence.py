"""The controller's cycle against outputs stored from the reference algorithm (the tree at commit f15a0f3,
which decodes and encodes every frame with cantools itself): 400 cycles of recorded feedback replayed through
``Controller.step`` (planner inline, engaged from cycle 50) send the same frames byte for byte, pass through
the same gate states, faults and events, and keep the same estimate.

The fixture (tests/data/cycle_equivalence/replay_400.json.gz) is written by this module run as a script,
``python tests/runtime/test_cycle_equivalence.py WRITE``, on the reference tree: it holds the feedback
frames (from a lockstep run of the simulated vehicle) and the per-cycle outputs."""

from __future__ import annotations

import gzip
import json
import math
import sys
from pathlib import Path

import can

FIXTURE = Path(__file__).resolve().parents[1] / "data" / "cycle_equivalence" / "replay_400.json.gz"
CYCLES = 400
ENGAGE_FROM = 50
CYCLE_NS = 10_000_000


def _controller(run):
    from vehicle.runtime.build import build_controller

    return build_controller(run.config, run.db, run.scenario.route_xy_m, run.controller.estimator.frame,
                            threaded=False)


def _num(v):
    return None if v is None or not math.isfinite(float(v)) else float(v)


def replay(controller, frames) -> list[dict]:
    """Each cycle's outputs for ``frames`` ((t_ns, id, data hex), ...) fed at 10 ms cycles."""
    t0, i, out = frames[0][0], 0, []
    now = t0 + CYCLE_NS
    while len(out) < CYCLES:
        batch = []
        while i < len(frames) and frames[i][0] <= now:
            t, aid, data = frames[i]
            batch.append(can.Message(arbitration_id=aid, data=bytes.fromhex(data), is_extended_id=False,
                                     timestamp=t / 1e9))
            i += 1
        controller.engage_request = len(out) >= ENGAGE_FROM
        tx = controller.step(batch, now)
        e, g = controller.estimate, controller.gate_output
        out.append({"tx": [[m.arbitration_id, bytes(m.data).hex()] for m in tx], "state": g.state.name,
                    "faults": int(g.faults), "enable": bool(g.enable), "events": [list(x) for x in g.events],
                    "left": _num(g.left_mps), "right": _num(g.right_mps),
                    "est": [bool(e.initialised), bool(e.healthy), bool(e.degraded)] + [_num(v) for v in (
                        e.x_m, e.y_m, e.yaw_rad, e.speed_mps, e.yaw_rate_radps, e.position_std_m, e.track_slip,
                        e.gyro_bias_radps)]})
        now += CYCLE_NS
    return out


def write_fixture() -> None:
    from lab.harness.lockstep_run import Run

    run = Run()
    frames = []
    run.hil.feedback_filter = lambda msg, now_ns: (frames.append((now_ns, msg.arbitration_id,
                                                                 bytes(msg.data).hex())), msg)[1]
    run.run(CYCLES * CYCLE_NS / 1e9 + 0.5)
    outputs = replay(_controller(run), frames)
    run.close()
    FIXTURE.parent.mkdir(parents=True, exist_ok=True)
    FIXTURE.write_bytes(gzip.compress(json.dumps({"frames": frames, "outputs": outputs}).encode(), mtime=0))


def test_the_cycle_sends_and_estimates_what_the_reference_did():
    from lab.harness.lockstep_run import Run

    stored = json.loads(gzip.decompress(FIXTURE.read_bytes()))
    run = Run()
    try:
        got = replay(_controller(run), [tuple(f) for f in stored["frames"]])
    finally:
        run.close()
    want = stored["outputs"]
    assert len(got) == len(want) == CYCLES
    engaged = 0
    for k, (g, w) in enumerate(zip(got, want)):
        for key in ("tx", "state", "faults", "enable", "events"):
            assert g[key] == w[key], (k, key, g[key], w[key])  # frames byte for byte, the gate's decisions
        for key in ("left", "right"):
            assert (g[key] is None) == (w[key] is None) and (g[key] is None or abs(g[key] - w[key]) <= 1e-9), (k, key)
        for a, b in zip(g["est"], w["est"]):  # the estimate to 1e-9 (bit-identical on the reference machine)
            assert (a is None) == (b is None) and (a is None or abs(a - b) <= 1e-9), (k, g["est"], w["est"])
        engaged += g["state"] == "ENGAGED"
    # the stored run exercises the whole chain: it engages and drives (every cycle sends a command frame)
    assert engaged > CYCLES // 2 and all(g["tx"] for g in got)


if __name__ == "__main__":
    if sys.argv[1:] == ["WRITE"]:
        write_fixture()
