"""The CNN-LSTM of paper §3.2 (Fig. 4): a per-step CNN encoder shared over T map stacks, an LSTM over
their encodings in time order, and a linear head to the 2H outputs (x, y of H future points in the ego
frame). Loss: the mean L2 distance between predicted and label points (eq. 8), ``trajectory_loss``.

The encoder is AlexNet-shaped (the paper's backbone, §3.2): an 11 × 11 stride-4 convolution, 5 × 5 and
three 3 × 3 convolutions with ReLU and overlapping 3 / 2 max pooling, then a linear layer to the
feature vector — narrower than AlexNet (``width``) to train on a 2-core CPU. Channels spanning orders of
magnitude (``log_scale``: the roughness, a variance whose rough-patch cells sit 400 standard deviations
above the median) enter as log(1 + x / scale), channels fed as slopes (``slope_channels``: M_h as the
rise per cell eq. 9 reads along a path, not as heights around the ego) as the magnitude of their grid
gradient or, with ``slope_form = "forward"``, as its signed component along the ego's heading, then every
channel is normalised by the training set's mean and std. Because it is applied to
each stack alone, a stack's encoding does not change as newer stacks arrive: at inference each tick
encodes only the newest stack (``encode``) and runs the LSTM over the T cached encodings
(``predict_from_encodings``; planning/prediction/streaming_predictor.py).
"""

from __future__ import annotations

import torch
from torch import nn

from planning.prediction.predictor_config import PredictorConfig, SlopeForm


class MapEncoder(nn.Module):
    def __init__(self, config: PredictorConfig):
        super().__init__()
        w, c = config.width, len(config.channels)
        self.features = nn.Sequential(
            nn.Conv2d(c, w, kernel_size=11, stride=4, padding=2), nn.ReLU(inplace=True),
            nn.MaxPool2d(kernel_size=3, stride=2),
            nn.Conv2d(w, 2 * w, kernel_size=5, padding=2), nn.ReLU(inplace=True),
            nn.MaxPool2d(kernel_size=3, stride=2),
            nn.Conv2d(2 * w, 3 * w, kernel_size=3, padding=1), nn.ReLU(inplace=True),
            nn.Conv2d(3 * w, 2 * w, kernel_size=3, padding=1), nn.ReLU(inplace=True),
            nn.Conv2d(2 * w, 2 * w, kernel_size=3, padding=1), nn.ReLU(inplace=True),
            nn.MaxPool2d(kernel_size=3, stride=2),
        )
        with torch.no_grad():
            n = self.features(torch.zeros(1, c, *config.map_shape)).numel()
        self.head = nn.Sequential(nn.Flatten(), nn.Linear(n, config.feature_dim), nn.ReLU(inplace=True))
        scale = [config.log_scale.get(name, 0.0) for name in config.channels]
        # derived from the config (not saved in the weights, so files from before log_scale still load)
        self.register_buffer("log_on", torch.tensor([s > 0 for s in scale], dtype=torch.bool).view(1, c, 1, 1),
                             persistent=False)
        self.register_buffer("log_inv_scale", torch.tensor([1.0 / s if s > 0 else 1.0 for s in scale],
                                                           dtype=torch.float32).view(1, c, 1, 1), persistent=False)
        self.register_buffer("slope_on", torch.tensor([name in config.slope_channels for name in config.channels],
                                                      dtype=torch.bool).view(1, c, 1, 1), persistent=False)
        self.any_slope = bool(config.slope_channels)
        self.slope_form = config.slope_form
        mean = torch.tensor(config.channel_mean or [0.0] * c, dtype=torch.float32).view(1, c, 1, 1)
        std = torch.tensor(config.channel_std or [1.0] * c, dtype=torch.float32).view(1, c, 1, 1)
        self.register_buffer("mean", mean)
        self.register_buffer("inv_std", 1.0 / std.clamp_min(1e-6))

    def transform(self, maps: torch.Tensor) -> torch.Tensor:
        """The log channels as log(1 + max(x, 0) / scale), the slope channels as ``grid_slope``, the others as
        they are (before normalisation)."""
        logged = torch.log(1.0 + torch.relu(maps) * self.log_inv_scale)
        out = torch.where(self.log_on, logged, maps)
        return torch.where(self.slope_on, grid_slope(maps, self.slope_form), out) if self.any_slope else out

    def forward(self, maps: torch.Tensor) -> torch.Tensor:
        """(B, C, ny, nx) -> (B, feature_dim)."""
        return self.head(self.features((self.transform(maps) - self.mean) * self.inv_std))


def grid_slope(maps: torch.Tensor, form: SlopeForm = "magnitude") -> torch.Tensor:
    """The slope of (B, C, ny, nx) maps in rise per cell: |∇z| (``"magnitude"``) or ∂z/∂x, the signed rise
    per column along the ego's heading (``"forward"``; the grid's columns are x, its rows y). Central
    differences inside, one-sided at the edges (numpy.gradient's; lab/training/trainer.py computes
    the input statistics with it)."""
    along_x = _difference(maps, 3)
    if form == "forward":
        return along_x
    return torch.sqrt(_difference(maps, 2) ** 2 + along_x ** 2)


def _difference(maps: torch.Tensor, dim: int) -> torch.Tensor:
    n = maps.shape[dim]
    first = maps.narrow(dim, 1, 1) - maps.narrow(dim, 0, 1)
    inner = (maps.narrow(dim, 2, n - 2) - maps.narrow(dim, 0, n - 2)) * 0.5
    last = maps.narrow(dim, n - 1, 1) - maps.narrow(dim, n - 2, 1)
    return torch.cat([first, inner, last], dim=dim)


class CnnLstm(nn.Module):
    kind = "cnn_lstm"

    def __init__(self, config: PredictorConfig):
        super().__init__()
        self.config = config
        self.encoder = MapEncoder(config)
        self.lstm = nn.LSTM(config.feature_dim, config.lstm_hidden, batch_first=True)
        self.drop = nn.Dropout(config.dropout)
        self.out = nn.Linear(config.lstm_hidden, 2 * config.horizon_steps)

    def encode(self, maps: torch.Tensor) -> torch.Tensor:
        return self.encoder(maps)

    def predict_from_encodings(self, encodings: torch.Tensor) -> torch.Tensor:
        """(B, T, F) encodings, oldest first -> (B, H, 2) points in the ego frame of the newest stack."""
        _, (h, _) = self.lstm(self.drop(encodings))
        return self.out(self.drop(h[-1])).view(-1, self.config.horizon_steps, 2)

    def forward(self, stacks: torch.Tensor) -> torch.Tensor:
        """(B, T, C, ny, nx) map stacks, oldest first -> (B, H, 2)."""
        b, t = stacks.shape[:2]
        enc = self.encode(stacks.reshape(b * t, *stacks.shape[2:])).view(b, t, -1)
        return self.predict_from_encodings(enc)


def trajectory_loss(predicted: torch.Tensor, label: torch.Tensor) -> torch.Tensor:
    """Eq. 8: the mean over samples and points of the L2 distance between predicted and label points."""
    return torch.linalg.vector_norm(predicted - label, dim=-1).mean()
