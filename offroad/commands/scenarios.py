"""`offroad scenarios`: list the built-in scenarios, or render one (heights, classes, route) to PNG (never
over an existing file without --force; written through a temporary name)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from foundation.output_file import check_output, save_figure
from sim_bridge.terrain.registry import GENERATORS, SCENARIO_NAMES, make_scenario


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--render", metavar="NAME", help="render this scenario to --out")
    p.add_argument("--out", type=Path, default=Path("scenario.png"), help="the PNG of --render (default scenario.png)")
    p.add_argument("--force", action="store_true", help="replace --out if it exists")
    p.add_argument("--seed", type=int, default=0)


def run(args: argparse.Namespace) -> int:
    if not args.render:
        for name in SCENARIO_NAMES:
            doc = sys.modules[GENERATORS[name].__module__].__doc__ or ""
            print(f"{name:11s} {doc.strip().splitlines()[0] if doc else ''}")
        return 0
    check_output(args.out, force=args.force)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = make_scenario(args.render, seed=args.seed)
    hm = s.heightmap
    extent = (hm.origin_x_m, hm.origin_x_m + hm.size_x_m, hm.origin_y_m, hm.origin_y_m + hm.size_y_m)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.5))
    im = axes[0].imshow(hm.heights_m, origin="lower", extent=extent, cmap="terrain")
    fig.colorbar(im, ax=axes[0], label="height (m)")
    axes[1].imshow(s.classes, origin="lower", extent=extent, cmap="tab10", vmin=0, vmax=9, interpolation="nearest")
    for ax, title in zip(axes, ("elevation", "terrain class")):
        ax.plot(*s.route_xy_m.T, "r-", lw=1.2, label="route")
        ax.plot(s.start.x_m, s.start.y_m, "k^", label="start")
        ax.set(title=f"{s.name}: {title}", xlabel="x east (m)", ylabel="y north (m)")
    axes[0].legend(loc="upper right")
    fig.tight_layout()
    save_figure(fig, args.out, dpi=90)
    print(f"wrote {args.out}")
    return 0
