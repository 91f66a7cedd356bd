"""Render the five maps of one stack side by side (matplotlib), with the route, guide point and ego.

Map frame axes: x forward to the right, y left upward; the ego footprint at the origin.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from foundation.output_file import save_figure
from perception.cloud_transform import route_to_map
from perception.map_stack import MapStack

PANELS = (  # layer, title, colour map, colour-bar label
    ("elevation_m", "M_h elevation", "terrain", "m"),
    ("roughness_m2", "M_r roughness", "magma", "m² (log)"),
    ("obstacle", "M_o obstacles", "Greys", "obstacle"),
    ("potential", "M_f potential field", "viridis", "U"),
    ("momentum", "M_u ego momentum", "coolwarm", "momentum"),
)


def render_maps(stack: MapStack, route_world_xy_m: np.ndarray, out: str | Path, title: str = "") -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.colors as mcolors
    import matplotlib.pyplot as plt

    g = stack.geometry
    extent = (g.x_min_m, g.x_max_m, g.y_min_m, g.y_max_m)
    route = route_to_map(route_world_xy_m, stack.ego)
    fig, axes = plt.subplots(1, len(PANELS), figsize=(4.2 * len(PANELS), 4.6))
    for ax, (name, label, cmap, unit) in zip(axes, PANELS):
        data = stack.layer(name).astype(np.float64)
        norm = None
        if name == "roughness_m2":
            norm = mcolors.LogNorm(vmin=1e-5, vmax=max(1e-4, float(data.max())))
            data = np.maximum(data, 1e-5)
        elif name == "obstacle":
            norm = mcolors.Normalize(vmin=0.0, vmax=1.0)
        elif name == "momentum":
            lim = float(np.abs(data).max()) or 1.0
            norm = mcolors.TwoSlopeNorm(vcenter=0.0, vmin=-lim, vmax=lim)
        im = ax.imshow(data, origin="lower", extent=extent, cmap=cmap, norm=norm, interpolation="nearest")
        if name == "elevation_m":  # hatch what no level observed: the pre-fill, not terrain
            ax.contourf(np.linspace(*extent[:2], g.nx), np.linspace(*extent[2:], g.ny), stack.unobserved,
                        levels=[0.5, 1.5], colors="none", hatches=["////"])
        fig.colorbar(im, ax=ax, shrink=0.8, label=unit)
        ax.plot(route[:, 0], route[:, 1], "r-", lw=1.2, label="route")
        ax.plot(*stack.guide_point_xy_m, "r*", ms=14, mec="k", label=f"guide ({stack.guide_kind})")
        ax.plot(0.0, 0.0, "w^", ms=10, mec="k", label="ego")
        ax.set(xlim=extent[:2], ylim=extent[2:], title=label, xlabel="x forward (m)")
    axes[0].set_ylabel("y left (m)")
    axes[0].legend(loc="lower left", fontsize=7)
    b = stack.binned
    cells = np.bincount(stack.observed_level.ravel(), minlength=g.levels + 1)
    fig.suptitle(f"{title}  points {b.points_used}/{b.points_in} used "
                 f"({b.dropped_non_finite} non-finite, {b.dropped_outside} outside); cells per level "
                 f"{cells[:-1].tolist()}, unobserved {cells[-1]}", fontsize=10)
    fig.tight_layout()
    out = save_figure(fig, out, dpi=80)
    plt.close(fig)
    return out
