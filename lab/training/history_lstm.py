"""The LSTM-only baseline of the paper's prediction table (§5.2): an LSTM over the ego's own past
positions — no maps — to the same 2H outputs. It answers how much of the prediction the maps carry.

Input per past step (the dataset's ``history_xy``, 2 s every 0.1 s in the ego frame of the newest
stack, the last point the ego): the position and its step from the previous one, scaled by
``position_scale_m`` and ``step_scale_m``.
"""

from __future__ import annotations

import torch
from pydantic import Field
from torch import nn

from foundation.config import StrictModel


class HistoryLstmConfig(StrictModel):
    ego_history_steps: int = Field(20, ge=2, le=100)
    horizon_steps: int = Field(60, ge=1, le=100)
    lstm_hidden: int = Field(128, ge=8, le=2048)
    position_scale_m: float = Field(10.0, gt=0.0)
    step_scale_m: float = Field(0.5, gt=0.0, description="a step of 0.5 m per 0.1 s is 5 m/s")

    def describe(self) -> str:
        return f"ego history of {self.ego_history_steps} points, H = {self.horizon_steps}"


class HistoryLstm(nn.Module):
    kind = "history_lstm"

    def __init__(self, config: HistoryLstmConfig):
        super().__init__()
        self.config = config
        self.lstm = nn.LSTM(4, config.lstm_hidden, num_layers=2, batch_first=True)
        self.out = nn.Linear(config.lstm_hidden, 2 * config.horizon_steps)

    def forward(self, history_xy: torch.Tensor) -> torch.Tensor:
        """(B, n, 2) past positions, oldest first -> (B, H, 2) in the same frame."""
        steps = torch.diff(history_xy, dim=1, prepend=history_xy[:, :1])
        x = torch.cat([history_xy / self.config.position_scale_m, steps / self.config.step_scale_m], dim=-1)
        _, (h, _) = self.lstm(x)
        return self.out(h[-1]).view(-1, self.config.horizon_steps, 2)
