"""`offroad train`: fit a predictor to a dataset's labels (eq. 8), early-stopped on validation ADE.

Each epoch is seeded from (seed, epoch) — batch order, mirroring and torch's generator — so a run
resumed from its checkpoint after epoch e continues exactly as if it had never stopped. After every
epoch ``OUT/checkpoint.pt`` (weights, optimiser, learning rate, best ADE so far, the history) is
replaced atomically; the best model so far is ``OUT/model.pt`` (lab/training/model_file.py)
with its metrics; ``OUT/history.json`` holds each epoch's loss, validation ADE/FDE and time.

The loss is eq. 8 against the label (the future fitted to its behaviour cluster, as the paper trains;
``target = "future"`` fits the recorded future instead); the validation ADE / FDE are always against
the recorded future itself, the figure the paper reports.

Under torchrun (WORLD_SIZE > 1) each process trains on its share of every batch in DistributedDataParallel
(lab/training/distributed.py: gloo on the CPU, NCCL on CUDA); the batches, the mirroring and the stops
are the single-process run's, every process validates the same synchronised weights, and rank 0 alone
writes the files and the log lines.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from foundation.output_file import atomic_write_text
from lab.dataset.dataset_files import DatasetFiles
from lab.training.batches import batch_inputs, epoch_chunk_batches, mirror_points
from lab.training.cnn_lstm import CnnLstm, trajectory_loss
from lab.training.distributed import (ranks_from_environment, shard_chunks, start_process_group,
                                      sum_over_processes, training_device)
from lab.training.history_lstm import HistoryLstm, HistoryLstmConfig
from lab.training.inference import BatchForward, batch_tensors, channel_index, predict
from lab.training.metrics import ade_fde
from lab.training.model_file import save_model
from lab.training.train_config import TrainConfig
from planning.prediction.predictor_config import PredictorConfig, SlopeForm

CHECKPOINT_FORMAT = "offroad-pilot training checkpoint 1"


class TrainingError(ValueError):
    """A training run that cannot start or resume as asked."""


def channel_statistics(ds: DatasetFiles, idx: np.ndarray, channels: list[int], n: int, rng: np.random.Generator,
                       log_scale: list[float] | None = None,
                       slope: list[bool] | None = None,
                       slope_form: SlopeForm = "magnitude") -> tuple[list[float], list[float]]:
    """Per-channel mean and std over ``n`` frames drawn from the samples ``idx`` (input normalisation),
    of log(1 + max(x, 0) / s) for channels with a log scale s > 0 and of the slope (``slope_form``: the
    gradient's magnitude or its component along x) for the ``slope`` ones (as the encoder transforms them:
    cnn_lstm.grid_slope)."""
    pick = rng.choice(idx, size=min(n, len(idx)), replace=False)
    frames = np.stack([ds.frames[int(ds.samples["run"][k])][int(ds.samples["frame"][k]), channels] for k in pick])
    frames = frames.astype(np.float64)
    for c, s in enumerate(log_scale or []):
        if s > 0:
            frames[:, c] = np.log1p(np.maximum(frames[:, c], 0.0) / s)
    for c, on in enumerate(slope or []):
        if on:
            d_rows, d_cols = np.gradient(frames[:, c], axis=(1, 2))
            frames[:, c] = d_cols if slope_form == "forward" else np.hypot(d_rows, d_cols)
    return frames.mean(axis=(0, 2, 3)).tolist(), frames.std(axis=(0, 2, 3)).tolist()


def build_model(ds: DatasetFiles, config: TrainConfig, train_idx: np.ndarray) -> CnnLstm | HistoryLstm:
    """A fresh model for ``config``; its output bias starts at the mean training label, so the first
    epoch refines the average trajectory instead of learning its 30 m scale from zero."""
    model = _fresh_model(ds, config, train_idx)
    with torch.no_grad():
        target = "label_xy" if config.target == "label" else "future_xy"
        model.out.bias.copy_(torch.from_numpy(np.asarray(ds.samples[target][train_idx], np.float64)
                                              .mean(axis=0).reshape(-1).astype(np.float32)))
    return model


def _fresh_model(ds: DatasetFiles, config: TrainConfig, train_idx: np.ndarray) -> CnnLstm | HistoryLstm:
    if config.model == "history_lstm":
        return HistoryLstm(HistoryLstmConfig(ego_history_steps=ds.samples["history_xy"].shape[1],
                                             horizon_steps=ds.config.horizon_steps, lstm_hidden=config.lstm_hidden))
    channels = config.channels or list(ds.channels)
    index = channel_index(ds, channels)
    log_scale = {k: v for k, v in config.log_scale.items() if k in channels}
    unknown = sorted(set(config.slope_channels) - set(ds.channels))
    if unknown:
        raise TrainingError(f"slope_channels {', '.join(unknown)}: the dataset's channels are {', '.join(ds.channels)}")
    slope = [c for c in channels if c in config.slope_channels]  # a dropped channel is no slope either
    mean, std = channel_statistics(ds, train_idx, index, config.normalisation_frames,
                                   np.random.default_rng([config.seed, 7]), [log_scale.get(c, 0.0) for c in channels],
                                   [c in slope for c in channels], config.slope_form)
    return CnnLstm(PredictorConfig(channels=channels, history_steps=ds.config.history_steps,
                                   horizon_steps=ds.config.horizon_steps, map_shape=tuple(ds.map_shape),
                                   width=config.width, feature_dim=config.feature_dim, lstm_hidden=config.lstm_hidden,
                                   dropout=config.dropout, log_scale=log_scale, slope_channels=slope,
                                   slope_form=config.slope_form,
                                   channel_mean=mean, channel_std=std))


class Trainer:
    def __init__(self, ds: DatasetFiles, out, config: TrainConfig = TrainConfig(), progress: bool = True,
                 device: str = "cpu"):
        self.ds, self.out, self.config = ds, Path(out), config
        self.ranks = ranks_from_environment()
        self.progress = progress and self.ranks.main
        self.device = training_device(device, self.ranks)
        self.train_idx = ds.indices("train")
        if config.max_train_samples is not None:
            self.train_idx = self.train_idx[:config.max_train_samples]
        self.val_idx = ds.indices("validation")
        if len(self.train_idx) == 0 or len(self.val_idx) == 0:
            raise TrainingError(f"{ds.root}: {len(self.train_idx)} training and {len(self.val_idx)} validation "
                                f"samples; training needs both (a --held-out dataset is for evaluation only)")
        if config.mirror and config.model == "cnn_lstm" and not ds.mirror_symmetric:
            raise TrainingError(f"{ds.root}: the map grid (origin {ds.map_origin_m}, {ds.map_shape} cells of "
                                f"{ds.cell_m} m) is not symmetric about the ego's x axis; mirroring would not "
                                f"mirror the terrain — train with mirror = false or rebuild the dataset")

    @property
    def checkpoint_path(self) -> Path:
        return self.out / "checkpoint.pt"

    def run(self, resume: bool = False, replace: bool = False) -> dict:
        """Train to the end (epochs, patience or time budget); return the best model's metrics.

        ``resume``: continue from the checkpoint in ``out``. ``replace``: start anew where ``out`` holds
        an earlier run; its files stay as they were until the new run's first epoch replaces them (each
        file is written through a temporary name)."""
        torch.set_num_threads(self.config.threads)
        self.out.mkdir(parents=True, exist_ok=True)
        if self.checkpoint_path.exists() and not (resume or replace):
            raise TrainingError(f"{self.checkpoint_path} exists: pass --resume to continue it, --force to replace "
                                f"it, or another --out")
        if resume and not self.checkpoint_path.exists():
            raise TrainingError(f"{self.checkpoint_path}: nothing to resume")
        grouped = start_process_group(self.ranks, self.device)
        try:
            return self._run(resume)
        finally:
            if grouped:
                torch.distributed.destroy_process_group()

    def _run(self, resume: bool) -> dict:
        torch.manual_seed(self.config.seed)
        model = build_model(self.ds, self.config, self.train_idx).to(self.device)
        step = BatchForward(model)
        if self.ranks.world > 1:
            step = torch.nn.parallel.DistributedDataParallel(
                step, device_ids=[self.device.index] if self.device.type == "cuda" else None)
        opt = torch.optim.Adam(model.parameters(), lr=self.config.learning_rate, weight_decay=self.config.weight_decay)
        state = {"epoch": 0, "best_ade": math.inf, "best_epoch": 0, "since_best": 0, "lr": self.config.learning_rate,
                 "history": [], "elapsed_s": 0.0, "done": False}
        if resume:
            state = self._restore(model, opt)
        started = time.monotonic() - state["elapsed_s"]
        state["stopped_by"] = self._stop_reason(state) if state["epoch"] else None
        state["done"] = state["stopped_by"] is not None
        while not state["done"]:
            epoch = state["epoch"] + 1
            for g in opt.param_groups:
                g["lr"] = state["lr"]
            t = time.monotonic()
            loss = self._train_epoch(model, step, opt, epoch)
            ade, fde = ade_fde(predict(model, self.ds, self.val_idx), self.ds.samples["future_xy"][self.val_idx])
            record = {"epoch": epoch, "train_loss_m": loss, "val_ade_m": ade, "val_fde_m": fde, "lr": state["lr"],
                      "seconds": time.monotonic() - t}
            state["history"].append(record)
            state["epoch"] = epoch
            if ade < state["best_ade"] - self.config.min_improvement_m:
                state.update(best_ade=ade, best_epoch=epoch, since_best=0)
                if self.ranks.main:
                    save_model(self.out / "model.pt", model, self._metrics(state, record))
            else:
                state["since_best"] += 1
                if state["since_best"] % self.config.lr_patience == 0:
                    state["lr"] *= self.config.lr_decay
            state["elapsed_s"] = time.monotonic() - started
            state["stopped_by"] = self._stop_reason(state)
            state["done"] = state["stopped_by"] is not None
            if not self.ranks.main:
                continue
            self._save_checkpoint(model, opt, state)
            atomic_write_text(self.out / "history.json", json.dumps(state["history"], indent=1))
            line = (f"epoch {epoch}: loss {loss:.3f} m, validation ADE {ade:.3f} m / FDE {fde:.3f} m"
                    f"{' (best)' if state['best_epoch'] == epoch else ''}, {record['seconds']:.0f} s")
            if self.progress:
                tqdm.write(line)
            else:
                print(line, flush=True)
        return self._metrics(state, state["history"][state["best_epoch"] - 1])

    def _stop_reason(self, state: dict) -> str | None:
        c = self.config
        if state["epoch"] >= c.epochs:
            return "epochs"
        if state["since_best"] >= c.patience:
            return "patience"
        if c.max_minutes is not None and state["elapsed_s"] >= c.max_minutes * 60:
            return "max_minutes"
        return None

    def _train_epoch(self, model, step, opt, epoch: int) -> float:
        """One pass over the training split; the mean loss over its samples (over every process's)."""
        c = self.config
        rng = np.random.default_rng([c.seed, epoch])
        torch.manual_seed(c.seed * 100003 + epoch)
        model.train()
        batches = epoch_chunk_batches(self.ds, self.train_idx, c.chunk_len, c.chunks_per_batch, rng)
        mirrors = rng.random(len(batches)) < 0.5 if c.mirror else np.zeros(len(batches), bool)
        index = channel_index(self.ds, model.config.channels) if isinstance(model, CnnLstm) else None
        total, count = 0.0, 0
        bar = tqdm(zip(batches, mirrors), total=len(batches), desc=f"epoch {epoch}", unit="batch",
                   disable=not self.progress, leave=False)
        for chunks, mirror in bar:
            mine = shard_chunks(chunks, self.ranks)
            # a process without a chunk of this batch still joins its gradient exchange: one sample, weight 0
            samples = np.concatenate(mine) if mine else chunks[0][:1]
            share = len(samples) * self.ranks.world / sum(len(k) for k in chunks) if mine else 0.0  # 1.0 alone
            inputs = batch_inputs(self.ds, samples, index) if index is not None else None
            label = self.ds.samples["label_xy" if c.target == "label" else "future_xy"][samples]
            label = torch.from_numpy(mirror_points(label) if mirror else np.asarray(label, dtype=np.float32))
            opt.zero_grad(set_to_none=True)
            loss = trajectory_loss(step(*batch_tensors(model, self.ds, samples, bool(mirror), inputs)),
                                   label.to(self.device))
            if not torch.isfinite(loss):
                raise TrainingError(f"epoch {epoch}: the loss became {loss.item()} (lower the learning rate)")
            (loss * share if self.ranks.world > 1 else loss).backward()  # DDP averages: the batch's mean
            if c.gradient_clip_norm is not None:
                torch.nn.utils.clip_grad_norm_(model.parameters(), c.gradient_clip_norm)
            opt.step()
            if mine:
                total += loss.item() * len(samples)
                count += len(samples)
            bar.set_postfix(loss=f"{total / max(count, 1):.3f}")
        total, count = sum_over_processes([total, count], self.ranks, self.device)
        return total / max(count, 1)

    def _metrics(self, state: dict, record: dict) -> dict:
        return {"epoch": record["epoch"], "val_ade_m": record["val_ade_m"], "val_fde_m": record["val_fde_m"],
                "train_loss_m": record["train_loss_m"], "train_samples": int(len(self.train_idx)),
                "val_samples": int(len(self.val_idx)), "dataset": str(self.ds.root),
                "train_config": self.config.model_dump(mode="json"), "stopped_by": state.get("stopped_by"),
                "elapsed_s": state.get("elapsed_s")}

    def _save_checkpoint(self, model, opt, state: dict) -> None:
        blob = {"format": CHECKPOINT_FORMAT, "train_config": self.config.model_dump(mode="json"),
                "model": model.state_dict(), "optimiser": opt.state_dict(), "state": state}
        tmp = self.checkpoint_path.with_name("checkpoint.pt.part")
        torch.save(blob, tmp)
        tmp.replace(self.checkpoint_path)

    def _restore(self, model, opt) -> dict:
        try:
            blob = torch.load(self.checkpoint_path, map_location="cpu", weights_only=False)
        except Exception as exc:  # noqa: BLE001
            raise TrainingError(f"{self.checkpoint_path}: unreadable checkpoint ({type(exc).__name__}: {exc})") from exc
        if not isinstance(blob, dict) or blob.get("format") != CHECKPOINT_FORMAT:
            raise TrainingError(f"{self.checkpoint_path}: not an {CHECKPOINT_FORMAT!r} file")
        theirs = TrainConfig(**blob["train_config"]).model_dump()
        mine = self.config.model_dump()
        for settings in (theirs, mine):  # None means all the dataset's channels: the same run as naming them
            settings["channels"] = settings["channels"] or list(self.ds.channels)
        differ = {k: (v, mine[k]) for k, v in theirs.items() if mine[k] != v
                  and k not in ("epochs", "patience", "max_minutes", "threads")}
        if differ:
            raise TrainingError(f"{self.checkpoint_path}: trained with other settings — "
                                + ", ".join(f"{k}: {a!r} there, {b!r} now" for k, (a, b) in differ.items()))
        model.load_state_dict(blob["model"])
        opt.load_state_dict(blob["optimiser"])
        return dict(blob["state"])  # run() decides again, under this run's epochs / patience / minutes
