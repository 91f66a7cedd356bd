"""Scenario names -> generators. An unknown name lists the valid ones."""

from __future__ import annotations

from typing import Callable

from sim_bridge.terrain.scenario import Scenario
from sim_bridge.terrain.scenarios import base, cross, long_curve, ramp, rough, undulate

GENERATORS: dict[str, Callable[..., Scenario]] = {
    "base": base.generate,
    "ramp": ramp.generate,
    "cross": cross.generate,
    "long_curve": long_curve.generate,
    "undulate": undulate.generate,
    "rough": rough.generate,
}

SCENARIO_NAMES = tuple(GENERATORS)


class UnknownScenarioError(ValueError):
    """The scenario name is not one of SCENARIO_NAMES."""


def make_scenario(name: str, seed: int = 0, extent_m: float = 320.0, cell_m: float = 0.2) -> Scenario:
    """Generate scenario ``name`` (seeded, deterministic)."""
    try:
        generator = GENERATORS[name]
    except KeyError:
        raise UnknownScenarioError(
            f"unknown scenario {name!r}; valid scenarios: {', '.join(SCENARIO_NAMES)} (or a DEM file: .npz, .npy, .asc)"
        ) from None
    return generator(extent_m=extent_m, cell_m=cell_m, seed=seed)
