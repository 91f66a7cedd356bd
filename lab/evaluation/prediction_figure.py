"""The paper's prediction figure, one per scenario: the newest map stack fused (elevation shaded, the
potential field's contours, obstacles in red), the recorded future (ground truth), its cluster label and
the predictions, in the ego frame of the sample."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from foundation.output_file import save_figure  # noqa: E402
from lab.dataset.dataset_files import DatasetFiles  # noqa: E402

STYLE = {"full": ("tab:red", "-", "CNN-LSTM (ours)"), "history_lstm": ("tab:orange", "-.", "LSTM-only"),
         "constant_velocity": ("0.35", ":", "constant velocity")}


def pick_sample(ds: DatasetFiles, idx: np.ndarray, scenario_mask: np.ndarray) -> int | None:
    """The test sample of the scenario whose recorded future turns most (largest |y| at 6 s) among those
    moving faster than 1 m/s — the kind the paper shows."""
    cand = idx[scenario_mask & (ds.samples["speed_mps"][idx] > 1.0)]
    if len(cand) == 0:
        return None
    return int(cand[np.argmax(np.abs(ds.samples["future_xy"][cand][:, -1, 1]))])


def prediction_figure(ds: DatasetFiles, k: int, predictions: dict[str, np.ndarray], path: Path, title: str) -> Path:
    """``predictions``: method name -> (H, 2) for sample ``k``."""
    stack = ds.stacks([k])[0, -1]
    ch = {c: stack[i] for i, c in enumerate(ds.channels)}
    ny, nx = ds.map_shape
    x0, y0 = ds.map_origin_m or (0.0, 0.0)
    extent = (x0, x0 + nx * ds.cell_m, y0, y0 + ny * ds.cell_m)
    fig, ax = plt.subplots(figsize=(7.5, 7.0), dpi=110)
    if "elevation_m" in ch:
        im = ax.imshow(ch["elevation_m"], origin="lower", extent=extent, cmap="terrain", alpha=0.85)
        fig.colorbar(im, ax=ax, shrink=0.7, label="elevation M_h (m)")
    if "roughness_m2" in ch:
        r = ch["roughness_m2"]
        ax.contour(r, levels=[np.percentile(r, 90)], origin="lower", extent=extent, colors="saddlebrown",
                   linewidths=0.6)
    if "potential" in ch:
        ax.contour(ch["potential"], levels=8, origin="lower", extent=extent, colors="k", linewidths=0.4, alpha=0.5)
    s = ds.samples
    ax.plot(s["future_xy"][k][:, 0], s["future_xy"][k][:, 1], "k-", lw=2.5, label="ground truth (recorded)")
    ax.plot(s["label_xy"][k][:, 0], s["label_xy"][k][:, 1], "b--", lw=1.5, label="label (fitted cluster)")
    for name, pts in predictions.items():
        color, ls, label = STYLE.get(name, ("tab:purple", "-", name))
        ax.plot(pts[:, 0], pts[:, 1], color=color, ls=ls, lw=1.8, label=label)
    ax.plot(s["history_xy"][k][:, 0], s["history_xy"][k][:, 1], color="0.2", lw=1.0, label="past 2 s")
    ax.plot([0], [0], "k^", ms=8)
    ax.set_xlabel("x ahead (m)")
    ax.set_ylabel("y left (m)")
    ax.set_title(title, fontsize=10)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_aspect("equal")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
    return path
