"""Training on several processes (torchrun): which process this is, its device, its share of a batch.

`torchrun --nproc-per-node N` (or one per machine with --nnodes) starts the processes with RANK,
WORLD_SIZE and LOCAL_RANK set; without them this is the one process of a single-process run. With
WORLD_SIZE > 1 the process group is gloo on the CPU and NCCL on CUDA, the model is wrapped in
DistributedDataParallel, and each batch's chunks are dealt out across the processes: process r takes
chunks r, r + W, r + 2W, … (DistributedSampler's unshuffled split, less its padding, which would count
a chunk twice). Each process weights its loss by its share of the batch's samples, so the gradient
DDP averages is the whole batch's mean (eq. 8 over the batch), as in a single-process run.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import torch
import torch.distributed as dist


@dataclass(frozen=True)
class Ranks:
    rank: int = 0
    world: int = 1
    local_rank: int = 0

    @property
    def main(self) -> bool:
        """Rank 0 alone writes the checkpoint, the model, the history and the log lines."""
        return self.rank == 0


def ranks_from_environment() -> Ranks:
    """RANK / WORLD_SIZE / LOCAL_RANK as torchrun sets them (absent: a single process)."""
    try:
        return Ranks(int(os.environ.get("RANK", 0)), int(os.environ.get("WORLD_SIZE", 1)),
                     int(os.environ.get("LOCAL_RANK", 0)))
    except ValueError as exc:
        raise ValueError(f"RANK / WORLD_SIZE / LOCAL_RANK must be integers ({exc})") from None


def training_device(name: str, ranks: Ranks) -> torch.device:
    """``cpu``, or ``cuda`` (process r on GPU LOCAL_RANK); ValueError naming the device where it is absent."""
    if name == "cpu":
        return torch.device("cpu")
    if name != "cuda":
        raise ValueError(f"--device {name!r}: cpu or cuda")
    if not torch.cuda.is_available():
        raise ValueError("--device cuda: no CUDA device here (torch.cuda.is_available() is False; this torch "
                         f"is {torch.__version__})")
    if ranks.local_rank >= torch.cuda.device_count():
        raise ValueError(f"--device cuda: LOCAL_RANK {ranks.local_rank} but {torch.cuda.device_count()} GPUs here")
    torch.cuda.set_device(ranks.local_rank)
    return torch.device("cuda", ranks.local_rank)


def start_process_group(ranks: Ranks, device: torch.device) -> bool:
    """Join torchrun's group (gloo on CPU, NCCL on CUDA) when there is more than one process; whether it did."""
    if ranks.world == 1 or dist.is_initialized():
        return False
    dist.init_process_group("nccl" if device.type == "cuda" else "gloo")
    return True


def shard_chunks(chunks: list[np.ndarray], ranks: Ranks) -> list[np.ndarray]:
    """This process's chunks of a batch: r, r + W, … (none where the batch has fewer than r + 1)."""
    return chunks[ranks.rank::ranks.world]


def sum_over_processes(values: list[float], ranks: Ranks, device: str | torch.device = "cpu") -> list[float]:
    """``values`` summed over every process (themselves in a single process), reduced on ``device`` (NCCL, the
    CUDA backend, reduces device tensors only; gloo reduces CPU tensors)."""
    if ranks.world == 1:
        return list(values)
    t = torch.tensor(values, dtype=torch.float64, device=device)
    dist.all_reduce(t)
    return t.cpu().tolist()
