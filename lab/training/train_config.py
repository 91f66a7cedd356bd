"""How a predictor is trained (`offroad train`): written into its checkpoint and model file."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from foundation.config import StrictModel
from planning.prediction.predictor_config import SlopeForm


class TrainConfig(StrictModel):
    model: Literal["cnn_lstm", "history_lstm"] = Field(
        "cnn_lstm", description="cnn_lstm: the paper's network on the map stacks; history_lstm: the baseline that "
                                "sees only the ego's past 2 s of positions")
    target: Literal["label", "future"] = Field(
        "label", description="what eq. 8 is fitted to: the label (the future fitted to its behaviour cluster, as the "
                             "paper trains, §3.2 d) or the recorded future itself")
    channels: list[str] | None = Field(None, description="map layers fed to the CNN (None: all the dataset's); "
                                                         "an ablation drops one")
    width: int = Field(16, ge=4, le=128)
    feature_dim: int = Field(128, ge=8, le=2048)
    lstm_hidden: int = Field(128, ge=8, le=2048)
    log_scale: dict[str, float] = Field(
        default_factory=lambda: {"roughness_m2": 1e-4},
        description="map layers fed as log(1 + x / scale): roughness (m², 1e-4 = a 1 cm height std) spans orders of "
                    "magnitude; linear, its rough cells reached 400 std above the median")
    slope_channels: list[str] = Field(
        default_factory=list, description="map layers fed as the magnitude of their gradient (rise per cell) instead "
                                          "of their values: [\"elevation_m\"] feeds M_h as slopes (none by default)")
    slope_form: SlopeForm = Field(
        "magnitude", description="the slope channels as |∇z| ('magnitude') or as the signed rise along the ego's "
                                 "heading ('forward'; PredictorConfig.slope_form)")
    dropout: float = Field(0.0, ge=0.0, lt=1.0, description="dropout on the encodings and the LSTM output")
    epochs: int = Field(30, ge=1, le=1000, description="at most this many passes over the training split")
    patience: int = Field(4, ge=1, le=100, description="stop after this many epochs without a better validation ADE")
    min_improvement_m: float = Field(0.001, ge=0.0, description="a validation ADE lower by less is no improvement")
    max_minutes: float | None = Field(None, gt=0.0, description="stop after the epoch that passes this wall time")
    learning_rate: float = Field(1e-3, gt=0.0, le=1.0)
    weight_decay: float = Field(1e-5, ge=0.0, le=1.0)
    gradient_clip_norm: float | None = Field(
        None, gt=0.0, le=1e4, description="scale each batch's gradient down to at most this L2 norm over every "
                                          "parameter (torch clip_grad_norm_; None: not clipped)")
    lr_decay: float = Field(0.5, gt=0.0, le=1.0, description="learning rate × this after lr_patience epochs in a row "
                                                           "without improvement")
    lr_patience: int = Field(1, ge=1, le=100, description="epochs without improvement before the learning rate decays "
                                                          "(1: after each; more waits out validation noise)")
    chunk_len: int = Field(8, ge=1, le=256, description="consecutive samples per chunk: they share map stacks, so a "
                                                        "chunk of L samples encodes L + T − 1 stacks, not L · T")
    chunks_per_batch: int = Field(8, ge=1, le=256)
    mirror: bool = Field(True, description="mirror half the batches about the ego's x axis (maps' rows flipped, "
                                           "y negated): the terrain's left and right are alike")
    max_train_samples: int | None = Field(None, ge=1, description="use only the first N training samples (a tiny "
                                                                  "pipeline check)")
    normalisation_frames: int = Field(256, ge=1, le=100000, description="frames drawn to estimate channel mean/std")
    threads: int = Field(2, ge=1, le=64)
    seed: int = 0
