"""Building blocks for the scenario generators: seeded spectral noise, smooth steps, route geometry."""

from __future__ import annotations

import numpy as np
from scipy import ndimage


def spectral_noise(
    shape: tuple[int, int], cell_m: float, rng: np.random.Generator, min_wavelength_m: float, max_wavelength_m: float,
    exponent: float = 2.0,
) -> np.ndarray:
    """Zero-mean, unit-std noise with a power-law spectrum (amplitude ∝ k^-exponent/2) band-limited to
    wavelengths in [min_wavelength_m, max_wavelength_m]. Seeded by ``rng``; float32."""
    ny, nx = shape
    white = rng.standard_normal(shape)
    spectrum = np.fft.rfft2(white)
    ky = np.fft.fftfreq(ny, d=cell_m)[:, None]
    kx = np.fft.rfftfreq(nx, d=cell_m)[None, :]
    k = np.hypot(kx, ky)
    band = (k >= 1.0 / max_wavelength_m) & (k <= 1.0 / min_wavelength_m)
    gain = np.where(band, np.power(np.maximum(k, 1e-9), -exponent / 2.0), 0.0)
    field = np.fft.irfft2(spectrum * gain, s=shape)
    std = field.std()
    if std == 0:
        return np.zeros(shape, dtype=np.float32)
    return ((field - field.mean()) / std).astype(np.float32)


def smoothstep(t: np.ndarray) -> np.ndarray:
    """C1 step from 0 (t <= 0) to 1 (t >= 1): 3t² − 2t³."""
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def polyline_distance(route_xy_m: np.ndarray, x_m: np.ndarray, y_m: np.ndarray, cell_m: float) -> np.ndarray:
    """Distance (m) from every grid sample to the route polyline.

    The route is rasterised densely (every cell/4) and an exact Euclidean distance transform is run on
    the grid, so the result is within one half cell of the true point-to-polyline distance.
    """
    nx, ny = len(x_m), len(y_m)
    seg = np.diff(route_xy_m, axis=0)
    lengths = np.hypot(seg[:, 0], seg[:, 1])
    pts = [route_xy_m[:1]]
    for p0, d, length in zip(route_xy_m[:-1], seg, lengths):
        n = max(2, int(np.ceil(length / (cell_m / 4))))
        t = np.linspace(0.0, 1.0, n)[1:, None]
        pts.append(p0 + t * d)
    pts = np.concatenate(pts)
    i = np.rint((pts[:, 0] - x_m[0]) / cell_m).astype(int)
    j = np.rint((pts[:, 1] - y_m[0]) / cell_m).astype(int)
    keep = (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
    free = np.ones((ny, nx), dtype=bool)
    free[j[keep], i[keep]] = False
    return (ndimage.distance_transform_edt(free) * cell_m).astype(np.float32)


def arc(center_xy: tuple[float, float], radius_m: float, start_rad: float, end_rad: float, step_m: float = 2.0) -> np.ndarray:
    """Points on a circular arc, every ``step_m`` along it (both ends included)."""
    n = max(2, int(np.ceil(abs(end_rad - start_rad) * radius_m / step_m)) + 1)
    a = np.linspace(start_rad, end_rad, n)
    return np.stack([center_xy[0] + radius_m * np.cos(a), center_xy[1] + radius_m * np.sin(a)], axis=1)


def densify(route_xy_m: np.ndarray, step_m: float = 2.0) -> np.ndarray:
    """Insert points so no segment is longer than ``step_m``; repeated points removed."""
    route = np.asarray(route_xy_m, dtype=np.float64)
    keep = np.concatenate([[True], np.hypot(*np.diff(route, axis=0).T) > 1e-9])
    route = route[keep]
    out = [route[:1]]
    for p0, p1 in zip(route[:-1], route[1:]):
        n = max(1, int(np.ceil(np.hypot(*(p1 - p0)) / step_m)))
        t = np.linspace(0.0, 1.0, n + 1)[1:, None]
        out.append(p0 + t * (p1 - p0))
    return np.concatenate(out)


def smooth(heights: np.ndarray, sigma_m: float, cell_m: float) -> np.ndarray:
    """Gaussian low-pass of a heightmap with standard deviation ``sigma_m``."""
    return ndimage.gaussian_filter(heights, sigma=sigma_m / cell_m, mode="nearest").astype(np.float32)
