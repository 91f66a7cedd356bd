"""The learner's J_h and J_r felt on the true terrain instead of read from the LiDAR maps — evaluation only.

`offroad eval selection|recovery|… --learner-costs terrain` (docs/weights.md) replaces, in every
weight frame, each candidate's height and roughness costs by the ones the simulated human feels on the same
path over the simulator's true surface (sim_bridge/human/terrain_feel.py: the same notions, divided by the
planner's physical scales). J_Γ and J_s are geometry and stay the planner's. The plans themselves are the
planner's, on its maps: only what the learner learns from changes. A learner that then recovers the human's
hidden weights where it did not is bounded by the maps' costs.

The terrain is regenerated from the collection's terrain seed, as lab/evaluation/human_identifiability.py
does; nothing onboard can have it.
"""

from __future__ import annotations

import numpy as np

from sim_bridge.human.terrain_feel import TerrainFeel


class TerrainCosts:
    def __init__(self, heightmap):
        self.feel = TerrainFeel(heightmap)

    def __call__(self, record, xy: np.ndarray, costs: np.ndarray) -> np.ndarray:
        """``costs`` (m, 4) of the candidates at ``xy`` (m, H + 1, 2; the frame of ``record.start_pose``, t = 0
        first) with J_h and J_r felt on the true terrain."""
        x0, y0, yaw = record.start_pose
        c, s = np.cos(yaw), np.sin(yaw)
        world = np.stack([x0 + c * xy[..., 0] - s * xy[..., 1], y0 + s * xy[..., 0] + c * xy[..., 1]], axis=-1)
        path = world[:, 1:]
        unused = np.zeros(path.shape[:2])  # the Frenet offsets and route headings only deviation reads
        felt = self.feel.costs(path, unused, unused, world[0, 0])
        out = np.array(costs, dtype=np.float64)
        out[:, :2] = felt[:, :2]
        return out


def terrain_costs_of(collection, run: dict) -> TerrainCosts:
    """The true-terrain costs of one run of an `offroad collect` directory (its collection.json entry)."""
    from lab.evaluation.human_identifiability import collection_configs
    from sim_bridge.scenario_source import load_scenario

    sim, _ = collection_configs(collection)
    if "terrain_seed" not in run:
        raise ValueError(f"{collection}: run {run.get('name', '?')} names no terrain seed (collection.json) — "
                         f"its terrain cannot be regenerated")
    return TerrainCosts(load_scenario(run["scenario"], sim.terrain, run["terrain_seed"], None, None, None, None).heightmap)
