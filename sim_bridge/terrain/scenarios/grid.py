"""The common grid and desert background every scenario generator starts from."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim_bridge.terrain.shapes import spectral_noise

MIN_EXTENT_M = 60.0


@dataclass
class ScenarioGrid:
    """Square grid of ``extent_m`` with vertex spacing ``cell_m``, plus its seeded random generator."""

    extent_m: float
    cell_m: float
    rng: np.random.Generator

    def __post_init__(self) -> None:
        if not (0.02 <= self.cell_m <= 0.2):
            raise ValueError(f"cell_m must be in [0.02, 0.2] m (issue #2: ≤ 0.2 m cells), got {self.cell_m}")
        if self.extent_m < MIN_EXTENT_M:
            raise ValueError(f"extent_m must be ≥ {MIN_EXTENT_M} m, got {self.extent_m}")
        n = int(round(self.extent_m / self.cell_m)) + 1
        self.x = np.arange(n) * self.cell_m
        self.y = np.arange(n) * self.cell_m
        self.xx, self.yy = np.meshgrid(self.x, self.y)

    @property
    def shape(self) -> tuple[int, int]:
        return self.xx.shape

    @property
    def center_m(self) -> float:
        return self.extent_m / 2.0

    def noise(self, min_wavelength_m: float, max_wavelength_m: float, exponent: float = 2.0) -> np.ndarray:
        return spectral_noise(self.shape, self.cell_m, self.rng, min_wavelength_m, max_wavelength_m, exponent)

    def desert(self, dune_amplitude_m: float = 0.35, ripple_amplitude_m: float = 0.015) -> np.ndarray:
        """Desert background: long low swells plus fine wind ripples (float32)."""
        swell = self.noise(25.0, 200.0, exponent=3.0) * dune_amplitude_m
        ripple = self.noise(0.4, 3.0, exponent=1.0) * ripple_amplitude_m
        return (swell + ripple).astype(np.float32)
