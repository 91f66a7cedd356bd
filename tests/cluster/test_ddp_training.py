"""`offroad train` under torchrun: two gloo processes in DistributedDataParallel end where one process does."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from lab.dataset.dataset_files import DatasetFiles
from offroad.main import main
from tests.cluster.tiny_dataset import TINY_TRAINING_TOML, write_tiny_dataset

ROOT = Path(__file__).resolve().parents[2]
# 3 chunks of up to 4 samples a batch: two processes take 2 and 1 chunks (and chunks differ in length), so the
# loss weighting by each process's share of the batch is what makes the averaged gradient the batch's mean
TRAIN_TOML = 'model = "cnn_lstm"\n' + TINY_TRAINING_TOML
# Float32 sums in another order: a process's partial sums of its share, then gloo's all-reduce, instead of
# one sum over the batch — each gradient element differs by a few ulp (~1e-7 relative) and Adam's steps of
# ~lr = 1e-3 carry that on for 2 epochs of ~6 batches: 1.2e-7 measured. 1e-5 is ~100x that and far below the
# 1.4e-2 that an unweighted share (each process's mean, not the batch's) gives here.
WEIGHT_TOLERANCE = 1e-5


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def weights(out: Path) -> dict[str, torch.Tensor]:
    return torch.load(out / "checkpoint.pt", map_location="cpu", weights_only=False)["model"]


def test_two_ddp_processes_train_the_single_process_model_to_reduction_order(tmp_path):
    ds = write_tiny_dataset(tmp_path / "ds")
    config = tmp_path / "train.toml"
    config.write_text(TRAIN_TOML)
    assert len(DatasetFiles(ds).indices("train")) == 58  # 2 runs x frames 1..29
    one = tmp_path / "one"
    assert main(["train", str(ds), "--out", str(one), "--config", str(config), "--no-progress"]) == 0
    two = tmp_path / "two"
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"}
    run = subprocess.run([sys.executable, "-m", "torch.distributed.run", "--nnodes", "1", "--nproc-per-node", "2",
                          "--master-addr", "127.0.0.1", "--master-port", str(free_port()),
                          "-m", "offroad.main", "train", str(ds), "--out", str(two), "--config", str(config),
                          "--no-progress"], env=env, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert run.returncode == 0, run.stderr[-3000:]
    assert run.stdout.count("epoch 2:") == 1  # rank 0 alone prints each epoch's line
    a, b = weights(one), weights(two)
    assert a.keys() == b.keys()
    worst = max((a[k].float() - b[k].float()).abs().max().item() for k in a)
    assert worst < WEIGHT_TOLERANCE, worst
    h1 = json.loads((one / "history.json").read_text())
    h2 = json.loads((two / "history.json").read_text())
    assert [e["epoch"] for e in h2] == [1, 2]
    for e1, e2 in zip(h1, h2):
        assert e2["train_loss_m"] == pytest.approx(e1["train_loss_m"], rel=1e-5)  # the mean over all 58 samples
        assert e2["val_ade_m"] == pytest.approx(e1["val_ade_m"], rel=1e-5)
    assert sorted(p.name for p in two.iterdir()) == ["checkpoint.pt", "history.json", "metrics.json", "model.pt"]


def test_cuda_is_refused_by_name_where_torch_sees_no_gpu(tmp_path, capsys):
    if torch.cuda.is_available():
        pytest.skip("this machine has a GPU: --device cuda trains there")
    ds = write_tiny_dataset(tmp_path / "ds")
    assert main(["train", str(ds), "--out", str(tmp_path / "out"), "--device", "cuda", "--no-progress"]) == 2
    assert "--device cuda: no CUDA device here" in capsys.readouterr().err
