"""The rows of the paper's prediction table (§5.2, Table "ADE and FDE ... ablation study"): the full
CNN-LSTM, the CNN-LSTM retrained without each of the four maps, the LSTM on the ego history only —
plus the constant-velocity baseline — and where each one's model lives.

A method's model is ``MODELS/<name>/model.pt`` (an `offroad train --out MODELS/<name>` directory, with
its checkpoint, so an interrupted evaluation resumes its training) or ``MODELS/<name>.pt`` (a shipped
file). ``ensure_trained`` trains what is missing on a training dataset (in ``MODELS/.<name>.build.tmp``,
renamed into place when done: an interrupted evaluation resumes there); ``ensure_all_trained`` trains
the methods one after the other or each as a task of its own (lab/cluster). The same method trained with
other seeds (``offroad train ... --seed K --out MODELS/<name>.seed<K>``, or ``MODELS/<name>.seed<K>.pt``)
is found by ``seed_model_paths``: the table then also compares the methods averaged over their seeds.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from lab.dataset.dataset_files import DatasetFiles
from lab.training.train_config import TrainConfig
from lab.training.trainer import Trainer

# the paper's figures (ADE, FDE in m) for each row, for the table's comparison column
PAPER = {"full": (0.136, 0.371), "without_elevation_m": (0.457, 0.671), "without_roughness_m2": (0.512, 0.799),
         "without_potential": (0.279, 0.814), "without_momentum": (0.592, 0.422), "history_lstm": (0.724, 1.097)}
TITLES = {"full": "CNN-LSTM, all four maps (ours)", "without_elevation_m": "without the elevation map M_h",
          "without_roughness_m2": "without the roughness map M_r", "without_potential": "without the potential field M_f",
          "without_momentum": "without the momentum map M_u", "history_lstm": "LSTM on the ego history only",
          "constant_velocity": "constant velocity"}


@dataclass(frozen=True)
class Method:
    name: str
    train: TrainConfig | None  # None: nothing to train (constant velocity)

    @property
    def title(self) -> str:
        return TITLES.get(self.name, self.name)


def prediction_methods(channels: list[str], base: TrainConfig = TrainConfig()) -> list[Method]:
    rows = [Method("full", base.model_copy(update={"channels": list(channels)}))]
    for c in channels:
        rows.append(Method(f"without_{c}", base.model_copy(update={"channels": [k for k in channels if k != c]})))
    rows.append(Method("history_lstm", base.model_copy(update={"model": "history_lstm", "channels": None})))
    rows.append(Method("constant_velocity", None))
    return rows


def model_path(models: Path, name: str) -> Path | None:
    for p in (models / name / "model.pt", models / f"{name}.pt"):
        if p.exists():
            return p
    return None


def seed_model_paths(models: Path, name: str) -> list[Path]:
    """The model files of ``name`` trained with other seeds, ``MODELS/<name>.seed<K>/model.pt`` or
    ``MODELS/<name>.seed<K>.pt``, in the order of K (one per K; a run directory before a file)."""
    found: dict[int, Path] = {}
    if not models.is_dir():
        return []
    pattern = re.compile(rf"{re.escape(name)}\.seed(\d+)(\.pt)?")
    for entry in sorted(models.iterdir()):
        m = pattern.fullmatch(entry.name)
        if m is None:
            continue
        path = entry if m.group(2) else entry / "model.pt"
        if path.is_file() and (int(m.group(1)) not in found or not m.group(2)):
            found[int(m.group(1))] = path
    return [found[k] for k in sorted(found)]


def needs_training(method: Method, models: Path, train_ds: DatasetFiles | None) -> bool:
    """Whether ``ensure_trained`` trains: a method with a model to train and a training dataset, whose
    model is missing or whose run directory holds a checkpoint (resumed: a finished run ends at once)."""
    if method.train is None or train_ds is None:
        return False
    return (models / method.name / "checkpoint.pt").exists() or model_path(models, method.name) is None


def ensure_trained(method: Method, models: Path, train_ds: DatasetFiles | None, progress: bool = True) -> Path:
    """The model file of ``method``: a finished run's, or trained (resumed from its checkpoint) on
    ``train_ds``; without a training dataset a missing model is an error naming the command.

    A run directory that holds a checkpoint (an `offroad train --out MODELS/<name>` run) is resumed in
    place. A new one is trained in ``MODELS/.<name>.build.tmp`` and renamed to ``MODELS/<name>`` when
    the training ends, so ``MODELS/<name>`` is always a finished run; a training stopped part way keeps
    its checkpoint there and the next call resumes from it."""
    run_dir = models / method.name
    if (run_dir / "checkpoint.pt").exists() and train_ds is not None:
        Trainer(train_ds, run_dir, method.train, progress=progress).run(resume=True)
        return run_dir / "model.pt"
    found = model_path(models, method.name)
    if found is not None:
        return found
    if train_ds is None:
        raise FileNotFoundError(f"{models}: no model for {method.name!r} ({run_dir / 'model.pt'} or "
                                f"{models / (method.name + '.pt')}); pass --train DS to train it")
    from foundation.output_file import resumable_output_directory

    # force: run_dir holds neither a model nor a checkpoint here, nothing of a run to keep
    with resumable_output_directory(run_dir, [train_ds.root], force=True, resume=True,
                                    finished_pieces="checkpoint.pt") as work:
        Trainer(train_ds, work, method.train, progress=progress).run(resume=(work / "checkpoint.pt").exists())
    return run_dir / "model.pt"


def train_method(method: Method, models: str, train_root: str, threads: int | None) -> str:
    """`ensure_trained` as a task of its own (lab/cluster: a pool process or a Ray task), on ``threads``
    torch threads where given (its share of the machine's cores); the model file's path."""
    if threads is not None:
        method = Method(method.name, method.train.model_copy(update={"threads": min(method.train.threads, threads)}))
    return str(ensure_trained(method, Path(models), DatasetFiles(train_root), progress=False))


def ensure_all_trained(methods: list[Method], models: Path, train_ds: DatasetFiles | None, progress: bool = True,
                       jobs: int = 1, ray_address: str | None = None) -> dict[str, Path]:
    """The model file of every method that has one (`ensure_trained`). Those to train are trained here one
    after the other (``jobs`` 1, no ``ray_address``), else each as a task on the process pool, ``jobs`` at
    a time, or on Ray (MODELS a path every node shares), each on min(its threads, cores // jobs) torch
    threads here — 1 on a Ray cluster, where each task holds one CPU — so the tasks do not oversubscribe
    the cores. Each task writes its own model directory; through the driver pass only the methods' settings,
    the paths and each model's path back."""
    trained = [m for m in methods if m.train is not None]
    to_train = [m for m in trained if needs_training(m, models, train_ds)]
    if to_train and (jobs > 1 or ray_address is not None):
        import os

        from lab.cluster.run_tasks import run_each
        from lab.cluster.sweep import LOCAL

        threads = max(1, (os.cpu_count() or 1) // jobs) if ray_address in (None, LOCAL) else 1
        root, data = str(Path(models).resolve()), str(Path(train_ds.root).resolve())
        done = run_each(train_method, [(m, root, data, threads) for m in to_train], jobs, ray_address)
        files = {m.name: models / Path(path).relative_to(root) for m, path in zip(to_train, done)}  # as given
        return {m.name: files[m.name] if m.name in files else ensure_trained(m, models, train_ds) for m in trained}
    return {m.name: ensure_trained(m, models, train_ds, progress=progress) for m in trained}
