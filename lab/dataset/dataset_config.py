"""What a dataset is built with (written into its manifest, checked again by the trainer and the model)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from foundation.config import StrictModel


class DatasetConfig(StrictModel):
    history_steps: int = Field(5, ge=1, le=50, description="T: map stacks per sample, the newest last (10 Hz)")
    horizon_steps: int = Field(60, ge=1, le=100, description="H: future points, every step_s (paper: 60 = 6 s)")
    step_s: float = Field(0.1, gt=0.0, le=1.0, description="spacing of the future points and of the maps")
    ego_history_steps: int = Field(20, ge=2, le=100,
                                   description="past ego positions per sample (the LSTM-only baseline's input), 2 s")
    block_s: float = Field(30.0, gt=0.0, le=3600.0, description="train / validation blocks of time")
    validation_fraction: float = Field(0.05, gt=0.0, lt=1.0, description="share of the blocks held out")
    split_by: Literal["scenario", "collection"] = Field(
        "scenario", description="scenario: every k-th block of each scenario's runs is validation, so every scenario "
                                "holds out its share; collection: every k-th block of all runs in order (it can "
                                "alias with the cycle over the scenarios — lab/dataset/time_split.py)")
    held_out: bool = Field(False, description="every sample is validation: a test set from a fresh collection "
                                              "(other terrain draws and human seeds) that no model trains on")
    seed: int = 0
    max_map_gap_s: float = Field(0.15, gt=0.0, le=1.0,
                                 description="consecutive map stacks of a sample at most this far apart")
    min_future_distance_m: float = Field(
        1.0, ge=0.0, le=100.0,
        description="a sample whose future never gets this far from where it starts is dropped as 'standing': "
                    "the simulated human never stops before its goal (and a stop at the goal ends the log, so "
                    "those futures run beyond it), so a standing future is the vehicle stuck — tracks spinning "
                    "on a crest or a climb — not driving to learn from; 0 keeps them (drivers who wait)")
    mode_change_margin_s: float = Field(
        2.0, ge=0.0, le=60.0,
        description="only MANNED driving is learned from: a sample whose span (its T map stacks and ego history "
                    "before, its future after) touches UNMANNED, ESTOP or unknown-mode time is dropped, and so is "
                    "one that comes within this many seconds of a mode change (a handover — the person reaching "
                    "for the switch, the vehicle slowing — is not steady driving); the log's own start and end are "
                    "no mode change (lab/dataset/drive_mode.py); 0: no margin")


class DatasetError(ValueError):
    """A log or dataset that cannot be used: missing, not MCAP, cut off, a channel missing or malformed."""
