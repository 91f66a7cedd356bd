"""The shape and size of the CNN-LSTM (written with every model file; a file is refused for another)."""

from __future__ import annotations

from typing import Literal

import pydantic
from pydantic import Field

from foundation.config import StrictModel

# what a slope channel carries (cnn_lstm.grid_slope): |∇z|, or the signed rise along the ego's heading
SlopeForm = Literal["magnitude", "forward"]


class ModelFileError(ValueError):
    """A model file or exported directory that cannot be used; the message names the file and why."""


class PredictorConfig(StrictModel):
    channels: list[str] = Field(default_factory=lambda: ["elevation_m", "roughness_m2", "potential", "momentum"],
                                min_length=1, description="the map layers fed to the encoder, in order")
    history_steps: int = Field(5, ge=1, le=50, description="T: map stacks per prediction")
    horizon_steps: int = Field(60, ge=1, le=100, description="H: predicted points (2H outputs)")
    map_shape: tuple[int, int] = (128, 128)
    width: int = Field(16, ge=4, le=128, description="channels of the first convolution (AlexNet: 64); the "
                                                    "later ones are 2×, 3×, 2×, 2× it")
    feature_dim: int = Field(128, ge=8, le=2048, description="the encoder's output per map stack")
    lstm_hidden: int = Field(128, ge=8, le=2048)
    dropout: float = Field(0.0, ge=0.0, lt=1.0, description="dropout on the stack encodings and the LSTM output "
                                                           "while training (none at inference)")
    log_scale: dict[str, float] = Field(
        default_factory=dict, description="channels fed as log(1 + max(x, 0) / scale) before normalisation: a "
                                          "layer spanning orders of magnitude (roughness, a variance in m²)")
    slope_channels: list[str] = Field(
        default_factory=list, description="channels fed as the magnitude of their gradient over the grid, rise per "
                                          "cell (central differences, one-sided at the edges): the slope a driver "
                                          "feels (eq. 9) rather than heights around the ego; none by default")
    slope_form: SlopeForm = Field(
        "magnitude", description="what a slope channel carries: 'magnitude' |∇z| (the steepness eq. 9 reads, any "
                                 "direction), 'forward' the signed rise per cell along the ego's x axis, its heading "
                                 "(+ uphill ahead: the sign the human's speed follows, slower climbing than descending)")
    channel_mean: list[float] | None = Field(None, description="per-channel input normalisation (from the training "
                                                               "set); None: 0")
    channel_std: list[float] | None = Field(None, description="per-channel input scale; None: 1")

    @pydantic.model_validator(mode="after")
    def _transforms_of_fed_channels(self) -> "PredictorConfig":
        for name in self.slope_channels:
            if name not in self.channels:
                raise ValueError(f"slope channel {name!r} is not fed to the encoder (channels {self.channels})")
            if self.log_scale.get(name, 0.0) > 0:
                raise ValueError(f"channel {name!r} cannot be fed both as a slope and log-scaled")
        return self

    def describe(self) -> str:
        return (f"channels {self.channels}, T = {self.history_steps}, H = {self.horizon_steps}, maps "
                f"{self.map_shape[0]} × {self.map_shape[1]}")
