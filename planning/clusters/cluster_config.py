"""Configuration of the behaviour trajectory clusters (§4.3.2). The paper gives only "segments of the
prediction's duration starting anywhere in B(S_i)"; every value below is our choice, explained."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from foundation.config import StrictModel


class ClusterConfig(StrictModel):
    duration_s: float = Field(6.0, gt=0.0, le=30.0, description="segment length = the prediction horizon (§3.2: 6 s)")
    dt_s: float = Field(0.1, gt=0.0, le=1.0, description="sample period; must be the primitive library's")
    include_start_point: bool = Field(
        False, description="False: the H = duration/dt points at t = dt … duration, the times of the network's "
                           "H future points (so d(Γ_k, Γ̃_pre) of eq. 16 compares equal times); True: t = 0 too "
                           "(H + 1 points, the first at the start pose)")
    start_step_s: float = Field(
        0.5, gt=0.0, le=30.0,
        description="segments start at t0 = 0, step, 2·step, … < the first primitive's duration; 0.5 s gives 6 "
                    "starts per pair (~500 candidates from 9 × 9 pairs), 0.1 s 30 starts")
    extension: Literal["hold", "none"] = Field(
        "hold",
        description="a segment starting at t0 > 0 outlasts two 3 s primitives: 'hold' appends the third "
                    "primitive that holds the second's end state (its bin's primitive that ends where it starts "
                    "with the least change of v and κ — 'keep'), so every segment is exactly duration_s and "
                    "made of library primitives; 'none' keeps only the starts that two primitives cover")
    dedup_tolerance_m: float = Field(
        0.05, ge=0.0, le=10.0,
        description="two candidates closer than this at every compared time are one (the later is dropped)")
    dedup_sample_step_s: float = Field(
        0.5, gt=0.0, le=30.0, description="times compared for near-duplicates and diversity: every 0.5 s and the end")
    max_candidates: int = Field(
        1000, ge=1, le=100_000,
        description="m: above it, the most mutually distant candidates are kept (farthest-point order, seeded with "
                    "the first generated: deterministic)")
    start_tolerance_bins: float | None = Field(
        0.5, ge=0.0, le=10.0,
        description="with the ego's actual (v, κ) given, keep segments whose start (v, κ) is within this many bin "
                    "spacings of it — a segment cut from mid-primitive starts at another speed, and one far from "
                    "the vehicle's is not drivable now; segments at t0 = 0 (the bin's own state) always stay; "
                    "None: no filter")
