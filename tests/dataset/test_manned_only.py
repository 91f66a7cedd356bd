"""Only MANNED driving becomes training data: a run handed over MANNED -> UNMANNED -> MANNED keeps the samples
of its two MANNED stretches that stay clear of both mode changes by the margin, and counts the rest; a log
that records no DRIVE_MODE is refused by name (lab/dataset/drive_mode.py, docs/prediction.md)."""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest

from can_dbc.values import DriveMode
from lab.dataset.dataset_config import DatasetConfig
from lab.dataset.dataset_files import DatasetFiles
from lab.dataset.drive_mode import ModeTimeline
from lab.dataset.run_logs import discover_runs
from lab.dataset.run_reader import read_run
from offroad.main import main

S = 1_000_000_000
HANDOVER_S, TAKEOVER_S, DRIVE_S = 12, 16, 30  # UNMANNED from 12 s, MANNED again from 16 s, the drive ends at 30 s


@pytest.fixture(scope="module")
def mixed_log(tmp_path_factory):
    """The simulated human drives `base` (200 m terrain, LiDAR 64 × 256, as tests/conftest.py's collection)
    for 30 s in the lockstep harness; the vehicle's mode switch goes to UNMANNED at 12 s and back to MANNED at
    16 s (SimulatedVehicle.mode_schedule; the ECU reports it in VEHICLE_STATUS.DRIVE_MODE). In between the
    controller, never engaged on a person's run, commands nothing: the vehicle stops. Returns the log dir."""
    import lab.harness.demo_runner as demo_runner
    from foundation.config import load_config
    from sim_bridge.human.human_config import HumanConfig
    from sim_bridge.human.human_driver import HumanDriver
    from sim_bridge.scenario_source import load_scenario
    from sim_bridge.sim_config import SimConfig
    from sim_bridge.simulated_vehicle import SimulatedVehicle

    root = tmp_path_factory.mktemp("mixed")
    (root / "sim.toml").write_text("[terrain]\nextent_m = 200.0\n[lidar]\nazimuth_steps = 256\n")
    sim = load_config(root / "sim.toml", SimConfig)
    scenario = load_scenario("base", sim.terrain, 0, None, None, None, None)
    schedule = ((HANDOVER_S * S, DriveMode.UNMANNED), (TAKEOVER_S * S, DriveMode.MANNED))
    with pytest.MonkeyPatch.context() as mp:  # the harness builds its vehicle; hand it the mode switch
        mp.setattr(demo_runner, "SimulatedVehicle", functools.partial(SimulatedVehicle, mode_schedule=schedule))
        summary = demo_runner.run_demo(scenario, sim, root / "logs", max_s=DRIVE_S, progress=False,
                                       human=HumanDriver(scenario, HumanConfig()), prefix="mixed")
    assert summary.goal_reached_s is None and summary.simulated_s == pytest.approx(DRIVE_S)
    return root / "logs"


@pytest.fixture(scope="module")
def mixed_dataset(mixed_log, tmp_path_factory):
    out = tmp_path_factory.mktemp("mixed_ds") / "ds"
    assert main(["dataset", "build", str(mixed_log), "--out", str(out), "--held-out", "--no-progress"]) == 0
    return DatasetFiles(out)


def test_only_the_manned_stretches_clear_of_the_mode_changes_make_samples(mixed_log, mixed_dataset):
    rec = read_run(discover_runs([mixed_log])[0].files)
    # The log says what happened: VEHICLE_STATUS every 20 ms from 0 s, decoded by the controller; the mode
    # changes at exactly 12 s and 16 s (the switch is applied at the cycle whose status reports it).
    assert rec.mode_source == "/can/decoded/VEHICLE_STATUS"
    modes = np.array(rec.status_mode)
    changes = np.flatnonzero(modes[1:] != modes[:-1]) + 1
    assert [(int(rec.status_stamp_ns[k]), modes[k]) for k in changes] == [(12 * S, "UNMANNED"), (16 * S, "MANNED")]
    # Map stacks every 0.1 s from 0.1 s to 29.9 s (299), the estimator's track from 0 to 29.99 s: nothing missing,
    # so every drop below is the mode's or a run edge's.
    frames_s = rec.frame_stamp_ns / S
    assert len(frames_s) == 299 and np.allclose(np.diff(frames_s), 0.1)
    assert rec.track_stamp_ns[0] == 0 and rec.track_stamp_ns[-1] == 29_990_000_000

    m, t0 = mixed_dataset.manifest, mixed_dataset.samples["t0_ns"]
    d = m["dropped"]
    # A sample at t0 spans [t0 − 1.9 s, t0 + 6.0 s]: 20 ego-history points (T = 5 stacks reach back only 0.4 s)
    # and H = 60 future points every 0.1 s. Margin 2 s (the default) at each mode change.
    assert m["config"]["mode_change_margin_s"] == 2.0
    # Run edges: the first 4 stacks lack T = 5 (0.1 … 0.4 s); 0.5 … 1.8 s lack 1.9 s of history (14);
    # 24.0 … 29.9 s lack 6 s of future before the track ends at 29.99 s (60).
    assert (d["maps_missing_or_gap"], d["history_beyond_track"], d["future_beyond_track"]) == (4, 14, 60)
    # UNMANNED [12 s, 16 s): touched when t0 + 6 ≥ 12 and t0 − 1.9 < 16, t0 = 6.0 … 17.8 s: 119 samples.
    assert d["unmanned"] == 119
    # The margin [10 s, 12 s) before the handover: t0 + 6 in [10, 12), t0 = 4.0 … 5.9 s (20); [16 s, 18 s) after
    # the takeover: t0 − 1.9 in [16, 18), t0 = 17.9 … 19.8 s (20).
    assert d["mode_change_margin"] == 40
    assert d["mode_unknown"] == 0  # a valid status every 20 ms throughout
    # Kept: 1.9 … 3.9 s (t0 + 6 < 10 s: 21 samples) and 19.9 … 23.9 s (t0 − 1.9 ≥ 18 s, to the track's end: 41).
    # 4 + 14 + 60 + 119 + 40 + 21 + 41 = 299 stacks. The human drives on in both stretches: none standing.
    assert d["standing"] == 0 and d["no_cluster"] == 0
    expected = np.concatenate([np.arange(19, 40), np.arange(199, 240)]) * (S // 10)
    assert np.array_equal(np.sort(t0), expected)
    # The manifest's seconds per mode: MANNED 0 … 12 s and 16 … 29.99 s, UNMANNED 12 … 16 s.
    assert m["mode_s"] == {"MANNED": pytest.approx(25.99, abs=0.002), "UNMANNED": 4.0, "ESTOP": 0.0, "unknown": 0.0}
    assert m["runs"][0]["mode_s"] == m["mode_s"] and m["runs"][0]["mode_source"] == "/can/decoded/VEHICLE_STATUS"


def test_the_margin_is_configured_and_validated(mixed_log, mixed_dataset, tmp_path, capsys):
    # Margin 0: only the UNMANNED span drops — t0 = 6.0 … 17.8 s as before (119); the 40 margin samples are kept.
    out = tmp_path / "no_margin"
    assert main(["dataset", "build", str(mixed_log), "--out", str(out), "--held-out", "--mode-change-margin", "0",
                 "--no-progress"]) == 0
    bare = DatasetFiles(out)
    assert bare.manifest["dropped"]["unmanned"] == 119 and bare.manifest["dropped"]["mode_change_margin"] == 0
    assert len(bare) == len(mixed_dataset) + 40
    # `offroad dataset info` prints the drops and the seconds of each mode, per run too
    capsys.readouterr()
    assert main(["dataset", "info", str(out)]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["dropped"]["unmanned"] == 119 and info["mode_s"]["UNMANNED"] == 4.0
    assert list(info["mode_s_per_run"].values()) == [info["mode_s"]]
    # a negative margin is refused, naming the setting
    assert main(["dataset", "build", str(mixed_log), "--out", str(tmp_path / "bad"), "--mode-change-margin", "-1",
                 "--no-progress"]) == 2
    assert "mode_change_margin_s" in capsys.readouterr().err
    with pytest.raises(ValueError, match="mode_change_margin_s"):
        DatasetConfig(mode_change_margin_s=120.0)


def _copy_without(src, dst, topics):
    """``src`` rewritten to ``dst`` without the channels ``topics`` (a log from a recorder that kept less)."""
    from mcap.reader import make_reader
    from mcap.writer import Writer

    dst.parent.mkdir(parents=True, exist_ok=True)
    with open(src, "rb") as f, open(dst, "wb") as g:
        writer = Writer(g)
        writer.start()
        schemas, channels = {}, {}
        for schema, channel, message in make_reader(f).iter_messages():
            if channel.topic in topics:
                continue
            if channel.id not in channels:
                sid = 0
                if schema is not None:
                    if schema.id not in schemas:
                        schemas[schema.id] = writer.register_schema(schema.name, schema.encoding, schema.data)
                    sid = schemas[schema.id]
                channels[channel.id] = writer.register_channel(channel.topic, channel.message_encoding, sid,
                                                               channel.metadata)
            writer.add_message(channels[channel.id], message.log_time, message.data, message.publish_time,
                               message.sequence)
        writer.finish()


def test_without_decoded_status_the_raw_frames_tell_the_mode_and_without_both_the_log_is_refused(
        mixed_log, mixed_dataset, tmp_path, capsys):
    [src] = discover_runs([mixed_log])[0].files
    # No /can/decoded/VEHICLE_STATUS: the raw /can/rx frames, judged as the controller's receiver judges them
    # (CRC, counter), give the same modes and so exactly the same samples.
    raw = tmp_path / "raw" / src.name
    _copy_without(src, raw, {"/can/decoded/VEHICLE_STATUS"})
    rec = read_run([raw])
    assert rec.mode_source == "/can/rx" and len(rec.status_stamp_ns) == 1500  # 30 s at 50 Hz
    assert main(["dataset", "build", str(raw.parent), "--out", str(tmp_path / "ds"), "--held-out",
                 "--no-progress"]) == 0
    again = DatasetFiles(tmp_path / "ds")
    assert np.array_equal(again.samples["t0_ns"], mixed_dataset.samples["t0_ns"])
    assert again.manifest["dropped"] == mixed_dataset.manifest["dropped"]
    # Neither: who drove cannot be told, and the log is refused by name rather than taken for MANNED.
    blind = tmp_path / "blind" / src.name
    _copy_without(src, blind, {"/can/decoded/VEHICLE_STATUS", "/can/rx"})
    assert read_run([blind]).mode_source is None  # reading it is no error (the recorded-future evaluation)
    capsys.readouterr()
    assert main(["dataset", "build", str(blind.parent), "--out", str(tmp_path / "ds2"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"{blind}: no DRIVE_MODE" in err and "/can/decoded/VEHICLE_STATUS" in err and "/can/rx" in err


def test_a_wholly_manned_run_loses_nothing_to_the_mode(manned_dataset):
    # The collection's run is MANNED from its first to its last status: its start and end are no mode change
    m = manned_dataset.manifest
    assert (m["dropped"]["unmanned"], m["dropped"]["mode_unknown"], m["dropped"]["mode_change_margin"]) == (0, 0, 0)
    assert m["mode_s"]["MANNED"] > 30.0 and m["mode_s"]["UNMANNED"] == m["mode_s"]["unknown"] == 0.0


def test_the_timeline_by_hand():
    # Statuses (s): MANNED 0 … 10 every 1 s but none at 4, 5 (hold 1.5 s: 3 … 4.5 known, 4.5 … 6 unknown),
    # ESTOP at 11, MANNED 12 … 20; the run's span 0 … 20 s.
    t = [0, 1, 2, 3, 6, 7, 8, 9, 10, 11, *range(12, 21)]
    modes = ["MANNED"] * 9 + ["ESTOP"] + ["MANNED"] * 9
    tl = ModeTimeline.from_status(np.array(t) * S, modes, int(1.5 * S), (0, 20 * S))
    # (segments are half-open; the last ends 1 ns past the run's last instant, which it holds)
    end = 20 * S + 1
    assert list(zip(tl.start_ns.tolist(), tl.end_ns.tolist(), tl.mode)) == [
        (0, 4.5 * S, "MANNED"), (4.5 * S, 6 * S, "unknown"), (6 * S, 11 * S, "MANNED"), (11 * S, 12 * S, "ESTOP"),
        (12 * S, end, "MANNED")]
    assert tl.seconds() == {"MANNED": 17.5, "UNMANNED": 0.0, "ESTOP": 1.0, "unknown": 1.5}
    # Margin 1 s at each boundary inside the run, none at its start (0 s) or end (20 s)
    assert tl.usable(S) == [(0, 3.5 * S), (7 * S, 10 * S), (13 * S, end)]
    lo = np.array([0.0, 3.0, 4.0, 7.0, 9.5, 10.5, 13.0, 15.0, -1.0]) * S
    hi = np.array([3.4, 3.6, 7.0, 9.9, 10.5, 12.5, 20.0, 21.0, 2.0]) * S
    assert tl.judge(lo, hi, S).tolist() == ["", "mode_change_margin", "mode_unknown", "", "mode_change_margin",
                                            "unmanned", "", "mode_unknown", "mode_unknown"]
