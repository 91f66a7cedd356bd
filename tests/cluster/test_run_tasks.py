"""lab/cluster: a sweep's tasks on the process pool and on Ray's local mode — results in order from the
files each task writes, ``resume`` skipping what is written, a killed worker's task run again once."""

from __future__ import annotations

import json
import subprocess
import sys
from concurrent.futures.process import BrokenProcessPool

import pytest

from lab.cluster.run_tasks import run_tasks
from lab.cluster.sweep import ClusterError
from tests.cluster.tasks import attempt, fail, square

BACKENDS = [None, "local"]  # the process pool; Ray on this machine (the package's instance: conftest.py)


@pytest.mark.parametrize("ray_address", BACKENDS, indirect=True)
def test_results_come_back_in_item_order_from_each_tasks_own_file(tmp_path, ray_address):
    rows = run_tasks(square, [3, 1, 2], tmp_path, name_of=lambda x: f"sq_{x}", jobs=2, ray_address=ray_address)
    assert [(r["x"], r["square"]) for r in rows] == [(3, 9), (1, 1), (2, 4)]  # 3², 1², 2², in the items' order
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sq_1.json", "sq_2.json", "sq_3.json"]
    assert json.loads((tmp_path / "sq_2.json").read_text())["square"] == 4  # 2² on disk, not only in memory
    assert len({r["pid"] for r in rows}) == 3  # a fresh worker process per task (max_tasks_per_child / max_calls 1)


def test_resume_reads_the_written_outputs_and_runs_only_the_missing_ones(tmp_path):
    (tmp_path / "sq_2.json").write_text(json.dumps({"x": 2, "square": -1, "pid": 0}))  # a marked earlier output
    rows = run_tasks(square, [1, 2], tmp_path, name_of=lambda x: f"sq_{x}", resume=True)
    assert [r["square"] for r in rows] == [1, -1]  # 1 run (1²), 2 read back as written (the marker -1)
    rows = run_tasks(square, [1, 2], tmp_path, name_of=lambda x: f"sq_{x}", resume=False)
    assert [r["square"] for r in rows] == [1, 4]  # without resume every task runs again: 2² = 4


@pytest.mark.parametrize("ray_address", BACKENDS, indirect=True)
def test_a_killed_workers_task_runs_again_once(tmp_path, ray_address):
    items = [(str(tmp_path), 0, 1), (str(tmp_path), 1, 0)]  # task 0's worker dies in its first attempt
    rows = run_tasks(attempt, items, tmp_path / "out", name_of=lambda i: f"t{i[1]}", jobs=2, ray_address=ray_address)
    assert rows[0] == {"x": 0, "attempts": 2}  # one death, one retry that returned
    assert rows[1]["x"] == 1 and rows[1]["attempts"] in (1, 2)  # on the pool, a task in flight in the broken pool reruns


@pytest.mark.parametrize("ray_address", BACKENDS, indirect=True)
def test_a_task_whose_worker_dies_twice_fails_the_sweep_after_one_retry(tmp_path, ray_address):
    with pytest.raises(ClusterError) as raised:  # a usage-level error the CLI names (exit 2), not a traceback
        run_tasks(attempt, [(str(tmp_path), 0, 5)], tmp_path / "out", name_of=lambda i: "t", ray_address=ray_address)
    if ray_address is None:
        assert "its worker died 2 times" in str(raised.value)
        assert isinstance(raised.value.__cause__, BrokenProcessPool)  # the pool's own error kept as the cause
    else:
        assert "WorkerCrashedError" in str(raised.value) or "died" in str(raised.value), raised.value
    assert len(list(tmp_path.glob("attempt_0_*"))) == 2  # the first run and its one retry (RETRIES = 1), no third
    assert not (tmp_path / "out" / "t.json").exists()  # no output for a task that never finished


def test_a_tasks_own_exception_is_raised_and_not_retried(tmp_path):
    with pytest.raises(ValueError, match="task 7 refuses"):
        run_tasks(fail, [7], tmp_path, name_of=lambda x: f"f{x}")
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_repeated_task_names_are_refused_before_anything_runs(tmp_path):
    with pytest.raises(ValueError, match="task names repeat"):
        run_tasks(square, [1, 2], tmp_path, name_of=lambda x: "same")


def test_ray_asked_for_without_ray_installed_names_the_extra():
    code = ("import sys; sys.modules['ray'] = None\n"  # an import of ray fails, as where it is not installed
            "from lab.cluster.sweep import Sweep, ClusterError\n"
            "try:\n    Sweep(1, 'local').__enter__()\nexcept ClusterError as e:\n    print(e)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "pip install 'offroad-pilot[cluster]'" in out
