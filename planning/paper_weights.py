"""The paper's table of human-like cost weights per scenario, (w_h, w_r, w_Γ, w_s) — one copy for the
planner's fixed-weight default (the base row), the runtime configuration and the simulated human's
hidden defaults (docs/design.md §6)."""

PAPER_WEIGHTS: dict[str, tuple[float, float, float, float]] = {
    "base": (0.184, 0.377, 0.167, 0.272), "ramp": (0.879, 0.085, 0.007, 0.028),
    "cross": (0.241, 0.542, 0.114, 0.102), "long_curve": (0.010, 0.019, 0.875, 0.097),
    "undulate": (0.848, 0.072, 0.014, 0.065), "rough": (0.177, 0.797, 0.012, 0.013),
}
