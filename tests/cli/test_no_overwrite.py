"""No command writes over its input, or over an existing output without --force; writes are atomic.

For every command that writes a file or a directory: an output that is one of its inputs is refused with
exit 2 and a message naming both (also with --force), the input left byte for byte; an existing output is
refused without --force and replaced with it; no temporary name is left after a success or a failure
(foundation/output_file.py). The inputs are the smallest real ones: a runtime log of a few CAN frames,
half a second of `offroad sim` on a 60 m terrain, one 8 s MANNED run of `offroad collect`, the shipped
CNN-LSTM.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import can
import pytest

from foundation.mcap.log_scan import scan_log
from foundation.output_file import (OutputError, check_output, output_directory, output_file, temporary_path)
from lab.training.result_models import result_model
from offroad.main import main
from vehicle.logging.runtime_log import RuntimeLog

REPO = Path(__file__).resolve().parents[2]
SMALL_SIM = "[terrain]\nextent_m = 60.0\n[lidar]\nazimuth_steps = 128\n"


def _digest(path: Path) -> tuple[int, str]:
    return path.stat().st_size, hashlib.sha256(path.read_bytes()).hexdigest()


def _tree_digest(directory: Path) -> dict[str, tuple[int, str]]:
    return {str(p.relative_to(directory)): _digest(p) for p in sorted(directory.rglob("*")) if p.is_file()}


def _leftovers(directory: Path) -> list[str]:
    """Temporary names (files or directories) anywhere below ``directory``."""
    return sorted(str(p) for p in directory.rglob(".*") if ".tmp" in p.name or p.name.endswith(".old"))


def _refused(capsys, argv: list[str], *words: str) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.startswith(f"offroad {argv[0]}: ")
    for word in words:
        assert word in err, err
    return err


@pytest.fixture(scope="module")
def can_log(tmp_path_factory) -> Path:
    """A closed runtime log with 20 CAN frames."""
    log = RuntimeLog(tmp_path_factory.mktemp("canlog"), fsync=False)
    for k in range(20):
        log.write_can_frame(can.Message(arbitration_id=0x101, data=bytes([k, 1]), is_extended_id=False), "tx",
                            1_000_000_000 + k * 10_000_000)
    assert log.close()
    return log.files[0]


@pytest.fixture(scope="module")
def sim_log(tmp_path_factory) -> Path:
    """Half a second of `offroad sim` (5 LiDAR scans with their map stacks): replay's and maps' input."""
    root = tmp_path_factory.mktemp("simlog")
    (root / "small.toml").write_text(SMALL_SIM)
    out = root / "run.mcap"
    assert main(["sim", "--scenario", "ramp", "--duration", "0.5", "--config", str(root / "small.toml"),
                 "--out", str(out), "--no-progress"]) == 0
    return out


@pytest.fixture(scope="module")
def collection(tmp_path_factory) -> Path:
    """`offroad collect --force` into a directory holding an earlier collection and a note: one 8 s MANNED
    run. The earlier collection's index and logs are gone, the note is kept."""
    root = tmp_path_factory.mktemp("collection")
    (root / "sim.toml").write_text("[terrain]\nextent_m = 100.0\n[lidar]\nazimuth_steps = 128\n")
    out = root / "logs"
    out.mkdir()
    (out / "collection.json").write_text(json.dumps({"runs": [], "complete": True}))
    (out / "collect_007_base_20260101T000000_000.mcap").write_bytes(b"an earlier collection's log")
    (out / "notes.txt").write_text("kept")
    argv = ["collect", "--scenarios", "base", "--minutes", "0.1", "--max-run-time", "8", "--config",
            str(root / "sim.toml"), "--out", str(out), "--no-progress"]
    assert main(argv) == 2  # a collection is there: --resume or --force
    assert main([*argv, "--force"]) == 0
    assert not (out / "collect_007_base_20260101T000000_000.mcap").exists()
    assert (out / "notes.txt").read_text() == "kept"
    index = json.loads((out / "collection.json").read_text())
    assert index["complete"] and [r["run"] for r in index["runs"]] == [0]
    assert len(list(out.glob("collect_000_base_*.mcap"))) == 1 and _leftovers(out) == []
    return out


# ---------------------------------------------------------------------------------------- the helper
def test_the_temporary_name_is_hidden_beside_the_output_with_its_suffix_last(tmp_path):
    assert temporary_path(tmp_path / "run.mcap") == tmp_path / f".run.{os.getpid()}.tmp.mcap"
    assert temporary_path(tmp_path / "out") == tmp_path / f".out.{os.getpid()}.tmp"


def test_a_write_that_fails_leaves_the_existing_file_and_no_temporary(tmp_path):
    out = tmp_path / "o.txt"
    out.write_text("old")
    with pytest.raises(RuntimeError, match="half way"):
        with output_file(out, force=True) as tmp:
            tmp.write_text("half a new file")
            raise RuntimeError("half way")
    assert out.read_text() == "old" and _leftovers(tmp_path) == []
    with output_file(out, force=True) as tmp:
        tmp.write_text("new")
    assert out.read_text() == "new" and _leftovers(tmp_path) == []


def test_the_same_file_by_another_name_is_refused_even_with_force(tmp_path):
    source = tmp_path / "in.mcap"
    source.write_bytes(b"input")
    (tmp_path / "hard.mcap").hardlink_to(source)
    (tmp_path / "soft.mcap").symlink_to(source)
    (tmp_path / "d").mkdir()
    for alias in (source, tmp_path / "hard.mcap", tmp_path / "soft.mcap", tmp_path / "d" / ".." / "in.mcap"):
        with pytest.raises(OutputError, match=f"is the input {source}"):
            check_output(alias, [source], force=True)
    assert source.read_bytes() == b"input"


def test_a_directory_build_that_fails_leaves_the_existing_directory(tmp_path):
    out = tmp_path / "ds"
    out.mkdir()
    (out / "old.txt").write_text("old")
    with pytest.raises(OutputError, match="exists and is not empty: pass --force to replace it"):
        with output_directory(out):
            pass
    with pytest.raises(RuntimeError):
        with output_directory(out, force=True) as tmp:
            (tmp / "new.txt").write_text("half")
            raise RuntimeError("failed")
    assert sorted(p.name for p in out.iterdir()) == ["old.txt"] and _leftovers(tmp_path) == []
    with output_directory(out, force=True) as tmp:
        (tmp / "new.txt").write_text("new")
    assert sorted(p.name for p in out.iterdir()) == ["new.txt"] and _leftovers(tmp_path) == []


# ---------------------------------------------------------------------------------------- log export
def test_log_export_over_its_input_is_refused_and_the_log_kept(can_log, capsys):
    before = _digest(can_log)
    for extra in ([], ["--force"]):
        _refused(capsys, ["log", "export", str(can_log), "--format", "asc", "--out", str(can_log), *extra],
                 f"--out {can_log} is the input {can_log}", "never written over its input")
    assert _digest(can_log) == before and _leftovers(can_log.parent) == []


def test_log_export_over_its_input_from_the_shell_exits_2_without_a_traceback(can_log):
    before = _digest(can_log)
    done = subprocess.run([sys.executable, "-m", "offroad.main", "log", "export", str(can_log), "--format", "asc",
                           "--out", str(can_log)], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert f"offroad log: error: --out {can_log} is the input {can_log}" in done.stderr
    assert _digest(can_log) == before


def test_log_export_replaces_an_existing_file_only_with_force(can_log, tmp_path, capsys):
    out = tmp_path / "frames.asc"
    out.write_text("an earlier export")
    _refused(capsys, ["log", "export", str(can_log), "--format", "asc", "--out", str(out)],
             f"--out {out} exists: pass --force to replace it")
    assert out.read_text() == "an earlier export"
    assert main(["log", "export", str(can_log), "--format", "asc", "--out", str(out), "--force"]) == 0
    assert len(list(can.ASCReader(out))) == 20 and _leftovers(tmp_path) == []


def test_a_failed_log_export_leaves_the_existing_file(tmp_path, capsys):
    log = RuntimeLog(tmp_path / "nocan", fsync=False)
    log.write_json("/state", "S", {}, {"x": 1}, 1)
    assert log.close()
    out = tmp_path / "frames.log"
    out.write_text("an earlier export")
    _refused(capsys, ["log", "export", str(log.files[0]), "--format", "candump", "--out", str(out), "--force"],
             "no CAN frames")
    assert out.read_text() == "an earlier export" and _leftovers(tmp_path) == []


# ---------------------------------------------------------------------------------------- replay
def test_replay_over_its_log_is_refused_and_the_log_kept(sim_log, capsys):
    before = _digest(sim_log)
    _refused(capsys, ["replay", str(sim_log), "--planner", "fixed:base", "--out", str(sim_log), "--force",
                      "--no-progress"], f"--out {sim_log} is the input {sim_log}")
    assert _digest(sim_log) == before and _leftovers(sim_log.parent) == []


def test_replay_replaces_an_existing_file_only_with_force(sim_log, tmp_path, capsys):
    out = tmp_path / "replay.mcap"
    out.write_bytes(b"an earlier replay")
    argv = ["replay", str(sim_log), "--planner", "fixed:base", "--out", str(out), "--max-frames", "2", "--no-progress"]
    _refused(capsys, argv, f"--out {out} exists: pass --force to replace it")
    assert out.read_bytes() == b"an earlier replay"
    _refused(capsys, [*argv[:-3], "--max-frames", "0", "--no-progress", "--force"], "--max-frames must be ≥ 1")
    assert out.read_bytes() == b"an earlier replay" and _leftovers(tmp_path) == []
    assert main([*argv, "--force"]) == 0
    assert scan_log(out).channels["/replay/plan"].count == 2 and _leftovers(tmp_path) == []


# ---------------------------------------------------------------------------------------- sim
def test_sim_over_its_configuration_is_refused(tmp_path, capsys):
    config = tmp_path / "small.toml"
    config.write_text(SMALL_SIM)
    before = _digest(config)
    _refused(capsys, ["sim", "--scenario", "ramp", "--duration", "0.5", "--config", str(config), "--out", str(config),
                      "--force", "--no-progress"], f"--out {config} is the input {config}")
    assert _digest(config) == before


def test_sim_replaces_an_existing_recording_only_with_force(tmp_path, capsys):
    config = tmp_path / "small.toml"
    config.write_text(SMALL_SIM)
    out = tmp_path / "run.mcap"
    out.write_bytes(b"an earlier recording")
    argv = ["sim", "--scenario", "ramp", "--duration", "0.5", "--config", str(config), "--out", str(out),
            "--no-progress"]
    _refused(capsys, argv, f"--out {out} exists: pass --force to replace it")
    _refused(capsys, [*argv[:4], "0", *argv[5:], "--force"], "duration must be > 0")  # a run that fails
    assert out.read_bytes() == b"an earlier recording" and _leftovers(tmp_path) == []
    assert main([*argv, "--force"]) == 0
    scan = scan_log(out)
    assert scan.has_summary and scan.channels["/lidar/points"].count == 5 and _leftovers(tmp_path) == []


# ---------------------------------------------------------------------------------------- maps, scenarios
def test_maps_over_its_recording_is_refused_and_an_existing_png_replaced_only_with_force(sim_log, tmp_path, capsys):
    before = _digest(sim_log)
    _refused(capsys, ["maps", str(sim_log), "--out", str(sim_log), "--force"], f"is the input {sim_log}")
    assert _digest(sim_log) == before
    out = tmp_path / "maps.png"
    out.write_bytes(b"an earlier picture")
    _refused(capsys, ["maps", str(sim_log), "--frame", "2", "--out", str(out)], "exists: pass --force to replace it")
    _refused(capsys, ["maps", str(sim_log), "--frame", "99", "--out", str(out), "--force"], "frame 99 out of range")
    assert out.read_bytes() == b"an earlier picture" and _leftovers(tmp_path) == []
    assert main(["maps", str(sim_log), "--frame", "2", "--out", str(out), "--force"]) == 0
    assert out.read_bytes().startswith(b"\x89PNG") and _leftovers(tmp_path) == []


def test_scenarios_render_replaces_an_existing_png_only_with_force(tmp_path, capsys):
    out = tmp_path / "ramp.png"
    out.write_bytes(b"an earlier picture")
    _refused(capsys, ["scenarios", "--render", "ramp", "--out", str(out)], "exists: pass --force to replace it")
    assert out.read_bytes() == b"an earlier picture"
    assert main(["scenarios", "--render", "ramp", "--out", str(out), "--force"]) == 0
    assert out.read_bytes().startswith(b"\x89PNG") and _leftovers(tmp_path) == []


# ---------------------------------------------------------------------------------------- vehicle-sim
def _vehicle_sim(tmp_path: Path, *extra: str) -> subprocess.CompletedProcess:
    """A kinematic vehicle that stops at once (--duration 0), in a process of its own (it sets signal handlers)."""
    return subprocess.run([sys.executable, "-m", "offroad.main", "vehicle-sim", "--scenario", "base", "--world",
                           "kinematic", "--bus", f"virtual:noov{os.getpid()}", "--duration", "0", *extra],
                          cwd=REPO, capture_output=True, text=True, timeout=120)


def test_vehicle_sim_outputs_are_never_an_input_and_replaced_only_with_force(tmp_path):
    config = tmp_path / "sim.toml"
    config.write_text("[terrain]\nextent_m = 100.0\n")
    before = _digest(config)
    route, summary = tmp_path / "route.gpx", tmp_path / "summary.json"
    refused = _vehicle_sim(tmp_path, "--config", str(config), "--summary", str(config), "--force")
    assert refused.returncode == 2 and "Traceback" not in refused.stderr
    assert f"--summary {config} is the input {config}" in refused.stderr and _digest(config) == before
    both = _vehicle_sim(tmp_path, "--write-route", str(route), "--summary", str(route))
    assert both.returncode == 2 and "--write-route and --summary are both" in both.stderr and not route.exists()
    summary.write_text("an earlier summary")
    refused = _vehicle_sim(tmp_path, "--write-route", str(route), "--summary", str(summary))
    assert refused.returncode == 2 and f"--summary {summary} exists: pass --force to replace it" in refused.stderr
    assert summary.read_text() == "an earlier summary" and not route.exists()  # refused before anything ran
    done = _vehicle_sim(tmp_path, "--write-route", str(route), "--summary", str(summary), "--force")
    assert done.returncode == 0, done.stderr
    assert json.loads(summary.read_text())["sim_s"] == 0.0 and "<rte>" in route.read_text()
    assert _leftovers(tmp_path) == []


# ---------------------------------------------------------------------------------------- primitives
def test_primitives_refuse_an_existing_library_or_orders_file_before_any_work(tmp_path, capsys):
    from planning.clusters.segment_orders import orders_file, orders_key
    from planning.primitive_planner import PLANNER_CLUSTERS
    from planning.primitives.library import PrimitiveLibrary, default_library_path

    out = tmp_path / "lib.npz"
    out.write_bytes(b"an earlier library")
    for name in ("lib.npz", "lib"):  # `--out lib` writes lib.npz
        _refused(capsys, ["primitives", "build", "--vehicle", "tracked", "--out", str(tmp_path / name)],
                 f"{out} exists: pass --force to replace it")
    assert out.read_bytes() == b"an earlier library"
    library = PrimitiveLibrary.load(default_library_path("tracked"), vehicle="tracked")
    orders = orders_file(tmp_path, "tracked", orders_key(library, PLANNER_CLUSTERS))
    orders.write_bytes(b"earlier orders")
    _refused(capsys, ["primitives", "segments", "--vehicle", "tracked", "--out", str(tmp_path)],
             f"the orders file {orders} exists: pass --force to replace it")
    assert orders.read_bytes() == b"earlier orders" and _leftovers(tmp_path) == []


# ---------------------------------------------------------------------------------------- dataset
def test_dataset_build_over_its_logs_is_refused_and_the_logs_kept(collection, capsys):
    before = _tree_digest(collection)
    log = next(collection.glob("collect_*.mcap"))
    for logs, out in ((collection, collection), (log, collection), (collection, collection / ".." / collection.name)):
        _refused(capsys, ["dataset", "build", str(logs), "--out", str(out), "--held-out", "--force", "--no-progress"],
                 "is or holds the input", "--force or not")
    assert _tree_digest(collection) == before and _leftovers(collection.parent) == []


def test_dataset_build_replaces_an_existing_dataset_only_with_force(collection, tmp_path, capsys):
    out = tmp_path / "ds"
    out.mkdir()
    (out / "old.txt").write_text("an earlier dataset")
    argv = ["dataset", "build", str(collection), "--out", str(out), "--held-out", "--no-progress"]
    _refused(capsys, argv, f"--out {out} exists and is not empty: pass --force to replace it")
    notes = tmp_path / "notes.mcap"
    notes.write_text("not a log")
    _refused(capsys, ["dataset", "build", str(notes), *argv[3:], "--force"], "not a readable MCAP log")  # fails
    assert sorted(p.name for p in out.iterdir()) == ["old.txt"] and _leftovers(tmp_path) == []
    assert main([*argv, "--force"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["frames", "manifest.json", "samples.npz"]
    assert json.loads((out / "manifest.json").read_text())["samples"]["validation"] >= 1
    assert _leftovers(tmp_path) == []


# ---------------------------------------------------------------------------------------- export-onnx
def test_export_onnx_never_replaces_the_models_directory_and_an_export_only_with_force(tmp_path, capsys):
    models = tmp_path / "models"
    models.mkdir()
    model = models / "full.pt"
    shutil.copyfile(result_model("full"), model)
    before = _digest(model)
    _refused(capsys, ["export-onnx", str(model), "--out", str(models), "--force"], f"holds the input {model}")
    assert _digest(model) == before
    out = tmp_path / "onnx"
    out.mkdir()
    (out / "old.txt").write_text("an earlier export")
    _refused(capsys, ["export-onnx", str(model), "--out", str(out)], "exists and is not empty: pass --force")
    _refused(capsys, ["export-onnx", str(model), "--out", str(out), "--force", "--tolerance", "-1"],
             "differs from torch")  # an export that fails its check
    assert sorted(p.name for p in out.iterdir()) == ["old.txt"] and _leftovers(tmp_path) == []
    assert main(["export-onnx", str(model), "--out", str(out), "--force"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["encoder.onnx", "predictor.json", "temporal.onnx"]
    assert _leftovers(tmp_path) == []


# ---------------------------------------------------------------------------------------- train, collect
def test_train_refuses_its_dataset_and_a_non_empty_out_without_resume_or_force(collection, tmp_path, capsys):
    ds = tmp_path / "ds"
    assert main(["dataset", "build", str(collection), "--out", str(ds), "--held-out", "--no-progress"]) == 0
    before = _tree_digest(ds)
    _refused(capsys, ["train", str(ds), "--out", str(ds), "--force"], f"is or holds the input {ds}")
    out = tmp_path / "run"
    out.mkdir()
    (out / "checkpoint.pt").write_bytes(b"an earlier training")
    _refused(capsys, ["train", str(ds), "--out", str(out)], "checkpoint.pt exists: pass --resume to continue it, "
                                                            "--force to replace it")
    (out / "checkpoint.pt").unlink()
    (out / "notes.txt").write_text("kept")
    _refused(capsys, ["train", str(ds), "--out", str(out)], "exists and is not empty: pass --force")
    _refused(capsys, ["train", str(ds), "--out", str(out), "--resume", "--force"], "pass one of them")
    assert _tree_digest(ds) == before and (out / "notes.txt").read_text() == "kept"


def test_collect_refuses_a_non_empty_out_and_its_own_configuration(collection, tmp_path, capsys):
    config = tmp_path / "sim.toml"
    config.write_text("[terrain]\nextent_m = 100.0\n")
    out = tmp_path / "logs"
    out.mkdir()
    (out / "notes.txt").write_text("kept")
    _refused(capsys, ["collect", "--minutes", "0.1", "--out", str(out), "--no-progress"],
             f"--out {out} exists and is not empty: pass --force")
    _refused(capsys, ["collect", "--minutes", "0.1", "--out", str(collection), "--no-progress"],
             "collection.json exists: pass --resume to continue that collection, --force to replace it")
    _refused(capsys, ["collect", "--minutes", "0.1", "--out", str(config), "--config", str(config), "--force"],
             f"is or holds the input {config}")
    assert (out / "notes.txt").read_text() == "kept" and config.read_text().startswith("[terrain]")


# ---------------------------------------------------------------------------------------- eval, results
def test_eval_refuses_its_inputs_a_non_empty_out_and_an_existing_page(collection, tmp_path, capsys):
    before = _tree_digest(collection)
    _refused(capsys, ["eval", "weights", "--logs", str(collection), "--out", str(collection), "--force"],
             f"is or holds the input {collection}")
    _refused(capsys, ["eval", "prediction", "--dataset", str(tmp_path), "--models", str(tmp_path / "m"),
                      "--out", str(tmp_path), "--force"], f"is or holds the input {tmp_path}")
    assert _tree_digest(collection) == before
    out = tmp_path / "results"
    out.mkdir()
    (out / "timing.md").write_text("an earlier table")
    for sub in (["timing"], ["closedloop"], ["selection", "--logs", str(collection)]):
        _refused(capsys, ["eval", *sub, "--out", str(out)], f"--out {out} exists and is not empty: pass --force")
    page = tmp_path / "RESULTS.md"
    page.write_text("an earlier page")
    _refused(capsys, ["eval", "all", "--logs", str(collection), "--out", str(tmp_path / "fresh"), "--results",
                      str(page)], f"--results {page} exists: pass --force to replace it")
    assert page.read_text() == "an earlier page" and (out / "timing.md").read_text() == "an earlier table"
    _refused(capsys, ["results", "--work", str(tmp_path / "work"), "--out", str(out), "--page", str(tmp_path / "P.md")],
             f"--out {out} exists and is not empty: pass --force")
    _refused(capsys, ["results", "--work", str(tmp_path / "work"), "--out", str(tmp_path / "fresh"), "--page",
                      str(page)], f"--page {page} exists: pass --force to replace it")
    assert page.read_text() == "an earlier page" and not (tmp_path / "work").exists()  # refused before any step


def test_run_refuses_a_summary_over_its_configuration_or_an_existing_file_before_the_bus_opens(tmp_path):
    offroad = str(Path(sys.executable).with_name("offroad"))
    route = tmp_path / "route.csv"
    route.write_text("lat,lon\n50.0,8.0\n50.001,8.0\n")
    cfg = tmp_path / "run.toml"
    cfg.write_text(f'[can]\ninterface = "virtual"\nchannel = "summary-refused"\n[route]\nfile = "{route}"\n'
                   f'[log]\ndirectory = "{tmp_path / "logs"}"\n')
    before = cfg.read_bytes()
    r = subprocess.run([offroad, "run", "--config", str(cfg), "--duration", "1", "--summary", str(cfg)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and f"--summary {cfg} is the input {cfg}" in r.stderr and "Traceback" not in r.stderr
    assert cfg.read_bytes() == before and not (tmp_path / "logs").exists()  # refused before anything ran
    summary = tmp_path / "s.json"
    summary.write_text("{}")
    r = subprocess.run([offroad, "run", "--config", str(cfg), "--duration", "1", "--summary", str(summary)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "exists: pass --force to replace it" in r.stderr
    r = subprocess.run([offroad, "run", "--config", str(cfg), "--duration", "1", "--summary", str(summary),
                        "--force"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert json.loads(summary.read_text())["cycles"] > 50  # 1 s at 100 Hz, replaced whole
    assert not list(tmp_path.glob(".s.json.*"))  # no temporary left
