"""Real elevation models as scenarios: GeoTIFF (.tif, rasterio), .npz (matplotlib's jacksboro_fault_dem.npz
format), .npy and ESRI ASCII grid (.asc), resampled onto the simulation's grid.

- GeoTIFF in a projected CRS in metres: placed by its own georeferencing — the cell size is the
  transform's pixel size, the geographic origin (local (0, 0), the window's south-west sample) the
  CRS's lat/lon of that point (sim_bridge/terrain/geotiff_dem.py); a geographic CRS is refused with
  the reason. A GeoTIFF without a CRS is not georeferenced (below).
- .npz with ``elevation`` and geographic bounds (``xmin``/``xmax`` = longitude of the first/last
  column, ``ymin``/``ymax`` = latitude of the first/last row, as matplotlib's sample stores them):
  resampled through pyproj from the UTM grid around the DEM's centre, which is also the geographic
  origin. A .npz without bounds needs a ``cellsize`` entry or ``dem_cell_m``.
- .npy: a 2-D array of heights in metres on a metric grid of ``dem_cell_m`` (row 0 = south).
- .asc: ESRI ASCII grid on a metric grid (``cellsize`` from its header, rows north first), NODATA
  cells filled from their nearest valid neighbour.

A DEM without georeferencing (.npy, .asc, .npz without bounds, a GeoTIFF without a CRS) is placed where
``origin_latlon`` (``--origin``) puts its south-west sample, or refused naming that option: it is never
put at a built-in origin without a word. A georeferenced one refuses ``origin_latlon`` (its own placement
would be overridden). The scenario's ``metadata`` says how it was placed (``placement``) and the DEM's
own cell size (``dem_cell_m``: east, north).

A window of ``extent_m`` at the centre is taken (the whole DEM if smaller) and bilinearly
resampled to ``cell_m``. Terrain classes come from slope and roughness.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
from scipy import ndimage

from foundation.geo.local_utm import LocalUtmFrame
from sim_bridge.terrain.geotiff_dem import GEOTIFF_SUFFIXES, GeoTiffError, read_geotiff
from sim_bridge.terrain.heightmap import Heightmap
from sim_bridge.terrain.scenario import Scenario, StartPose, TerrainClass, start_on_route
from sim_bridge.terrain.shapes import densify, smooth

DEM_SUFFIXES = (*GEOTIFF_SUFFIXES, ".npz", ".npy", ".asc")
RAMP_SLOPE = 0.15
ROUGH_STD_M = 0.05
ROUTE_MARGIN_M = 20.0


class DemError(ValueError):
    """A DEM file is missing, unreadable, corrupt or holds no valid data; the message names the file."""


def is_dem_path(name: str) -> bool:
    return Path(name).suffix.lower() in DEM_SUFFIXES


def load_dem_scenario(path: str | Path, cell_m: float = 0.2, extent_m: float = 320.0, dem_cell_m: float | None = None,
                      route_xy_m: np.ndarray | None = None, start: StartPose | None = None,
                      origin_latlon: tuple[float, float] | None = None, seed: int = 0) -> Scenario:
    """The scenario of the DEM at ``path`` (module docstring); DemError naming the file and what is missing."""
    path = Path(path)
    if not path.is_file():
        raise DemError(f"{path}: DEM file not found")
    suffix = path.suffix.lower()
    if suffix in GEOTIFF_SUFFIXES:
        heights, origin, placement, dem_cell = _load_geotiff(path, cell_m, extent_m, dem_cell_m, origin_latlon)
    elif suffix == ".npz":
        heights, origin, placement, dem_cell = _load_npz(path, cell_m, extent_m, dem_cell_m, origin_latlon)
    elif suffix == ".npy":
        if dem_cell_m is None:
            raise DemError(f"{path}: a .npy DEM carries no cell size; give it (--dem-cell-size)")
        grid = _fill_nodata(path, _read_npy(path))
        heights, origin, placement = _place_metric(path, grid, dem_cell_m, dem_cell_m, cell_m, extent_m, origin_latlon,
                                                   "a .npy array")
        dem_cell = (dem_cell_m, dem_cell_m)
    elif suffix == ".asc":
        grid, asc_cell = _read_asc(path)
        heights, origin, placement = _place_metric(path, _fill_nodata(path, grid), asc_cell, asc_cell, cell_m, extent_m,
                                                   origin_latlon, "an ESRI ASCII grid (no CRS)")
        dem_cell = (asc_cell, asc_cell)
    else:
        raise DemError(f"{path}: unknown DEM format {suffix!r}; supported: {', '.join(DEM_SUFFIXES)}")
    heightmap = Heightmap(heights.astype(np.float32), cell_m)
    classes = classify(heightmap)
    route = densify(route_xy_m if route_xy_m is not None else choose_route(heightmap), step_m=2.0)
    return Scenario(name=f"dem:{path.name}", heightmap=heightmap, classes=classes, route_xy_m=route,
                    start=start or start_on_route(route), origin_lat_deg=origin[0], origin_lon_deg=origin[1],
                    seed=seed, description=f"elevation model {path}, placed by {placement}",
                    metadata={"placement": placement, "dem_cell_m": dem_cell})


def _load_geotiff(path: Path, cell_m: float, extent_m: float, dem_cell_m: float | None,
                  origin_latlon: tuple[float, float] | None):
    try:
        tif = read_geotiff(path)
    except GeoTiffError as exc:
        raise DemError(str(exc)) from None
    grid = _fill_nodata(path, _as_grid(path, tif.heights))
    if tif.cell_x_m is None:  # no transform at all
        if dem_cell_m is None:
            raise DemError(f"{path}: the GeoTIFF has no geotransform, so no cell size; give it (--dem-cell-size)")
        cell_x = cell_y = dem_cell_m
    elif dem_cell_m is not None and dem_cell_m != tif.cell_x_m:
        raise DemError(f"{path}: the GeoTIFF's own cell size is {tif.cell_x_m} × {tif.cell_y_m} m; --dem-cell-size "
                       f"{dem_cell_m} applies to DEMs without one")
    else:
        cell_x, cell_y = tif.cell_x_m, tif.cell_y_m
    if tif.crs is None:
        heights, origin, placement = _place_metric(path, grid, cell_x, cell_y, cell_m, extent_m, origin_latlon,
                                                   "a GeoTIFF without a CRS")
        return heights, origin, placement, (cell_x, cell_y)
    if origin_latlon is not None:
        raise DemError(f"{path}: the GeoTIFF is georeferenced ({tif.crs_name}) and placed by it; --origin applies to "
                       f"DEMs without georeferencing")
    size_x, size_y = (grid.shape[1] - 1) * cell_x, (grid.shape[0] - 1) * cell_y
    xs, ys = _metric_window(path, size_x, size_y, cell_m, extent_m)
    lat0, lon0 = tif.latlon(tif.sw_x_m + xs[0], tif.sw_y_m + ys[0])
    origin = (float(lat0), float(lon0))
    try:
        frame = LocalUtmFrame(*origin)
    except ValueError as exc:
        raise DemError(f"{path}: its georeferencing places it outside the simulator's UTM frame: {exc}") from None
    if frame.crs.equals(tif.crs):  # the DEM is on the frame's own UTM grid: local metres are its own offsets
        jj, ii = np.meshgrid(ys / cell_y, xs / cell_x, indexing="ij")
    else:  # another projected CRS: each local sample through lat/lon into the DEM's grid (its convergence, scale)
        from pyproj import Transformer

        xx, yy = np.meshgrid(xs - xs[0], ys - ys[0])
        lat, lon = frame.to_latlon(xx, yy)
        mx, my = Transformer.from_crs("EPSG:4326", tif.crs, always_xy=True).transform(lon, lat)
        jj, ii = (my - tif.sw_y_m) / cell_y, (mx - tif.sw_x_m) / cell_x
    heights = ndimage.map_coordinates(grid, [jj, ii], order=1, mode="nearest")
    return heights, origin, f"its georeferencing ({tif.crs_name})", (cell_x, cell_y)


def _read_npy(path: Path) -> np.ndarray:
    try:
        data = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise DemError(f"{path}: not a readable .npy array: {exc}") from None
    return _as_grid(path, data)


def _as_grid(path: Path, data) -> np.ndarray:
    data = np.asarray(data)
    if data.ndim != 2 or min(data.shape) < 2 or not np.issubdtype(data.dtype, np.number):
        raise DemError(f"{path}: elevation must be a numeric 2-D array of at least 2×2, got {data.dtype} {data.shape}")
    return data.astype(np.float64)


def _load_npz(path: Path, cell_m: float, extent_m: float, dem_cell_m: float | None,
              origin_latlon: tuple[float, float] | None):
    try:
        with np.load(path, allow_pickle=False) as npz:
            entries = {k: npz[k] for k in npz.files}
    except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
        raise DemError(f"{path}: not a readable .npz archive: {exc}") from None
    if "elevation" not in entries:
        raise DemError(f"{path}: no 'elevation' array (entries: {', '.join(sorted(entries)) or 'none'})")
    grid = _fill_nodata(path, _as_grid(path, entries["elevation"]))
    bounds = ("xmin", "xmax", "ymin", "ymax")
    if all(k in entries for k in bounds):
        if origin_latlon is not None:
            raise DemError(f"{path}: the .npz has geographic bounds and is placed by them; --origin applies to DEMs "
                           f"without georeferencing")
        heights, origin = _resample_geographic(path, grid, *(float(entries[k]) for k in bounds), cell_m, extent_m)
        return heights, origin, "its geographic bounds", None
    cell = dem_cell_m if dem_cell_m is not None else (float(entries["cellsize"]) if "cellsize" in entries else None)
    if cell is None:
        raise DemError(f"{path}: no geographic bounds ({', '.join(bounds)}) and no 'cellsize'; give --dem-cell-size")
    heights, origin, placement = _place_metric(path, grid, cell, cell, cell_m, extent_m, origin_latlon,
                                               "a .npz without geographic bounds")
    return heights, origin, placement, (cell, cell)


def _read_asc(path: Path) -> tuple[np.ndarray, float]:
    try:
        lines = path.read_text(encoding="ascii").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise DemError(f"{path}: cannot read ESRI ASCII grid: {exc}") from None
    header: dict[str, float] = {}
    body_start = 0
    for body_start, line in enumerate(lines):
        parts = line.split()
        if len(parts) == 2 and parts[0][0].isalpha():
            try:
                header[parts[0].lower()] = float(parts[1])
            except ValueError:
                raise DemError(f"{path}: header line {body_start + 1} {line!r} has no numeric value") from None
        else:
            break
    for key in ("ncols", "nrows", "cellsize"):
        if key not in header:
            raise DemError(f"{path}: ESRI ASCII grid header lacks {key!r}")
    ncols, nrows = int(header["ncols"]), int(header["nrows"])
    try:
        values = np.array(" ".join(lines[body_start:]).split(), dtype=np.float64)
    except ValueError as exc:
        raise DemError(f"{path}: grid body holds a non-numeric value: {exc}") from None
    if values.size != ncols * nrows:
        raise DemError(f"{path}: header says {nrows}×{ncols} = {nrows * ncols} values, body holds {values.size}")
    grid = values.reshape(nrows, ncols)[::-1]  # first row is the northernmost: make row 0 the south
    if "nodata_value" in header:
        grid = np.where(grid == header["nodata_value"], np.nan, grid)
    return _as_grid(path, grid), header["cellsize"]


def _fill_nodata(path: Path, grid: np.ndarray) -> np.ndarray:
    invalid = ~np.isfinite(grid)
    if invalid.all():
        raise DemError(f"{path}: every cell is nodata")
    if invalid.any():
        _, (jj, ii) = ndimage.distance_transform_edt(invalid, return_indices=True)
        grid = grid[jj, ii]
    return grid


def _window(n_out: int, cell_m: float, size_m: float) -> np.ndarray:
    """Sample positions (m) of a centred window of n_out samples inside [0, size_m]."""
    span = (n_out - 1) * cell_m
    return (size_m - span) / 2.0 + np.arange(n_out) * cell_m


def _n_samples(extent_m: float, available_m: float, cell_m: float) -> int:
    return int(np.floor(min(extent_m, available_m) / cell_m + 1e-9)) + 1


def _metric_window(path: Path, size_x_m: float, size_y_m: float, cell_m: float,
                   extent_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The window's sample positions (m from the DEM's south-west sample), east and north."""
    xs = _window(_n_samples(extent_m, size_x_m, cell_m), cell_m, size_x_m)
    ys = _window(_n_samples(extent_m, size_y_m, cell_m), cell_m, size_y_m)
    if len(xs) < 2 or len(ys) < 2:
        raise DemError(f"{path}: DEM of {size_x_m:.1f} m × {size_y_m:.1f} m is smaller than one {cell_m} m cell")
    return xs, ys


def _place_metric(path: Path, grid: np.ndarray, cell_x_m: float, cell_y_m: float, cell_m: float, extent_m: float,
                  origin_latlon: tuple[float, float] | None, what: str):
    """A DEM without georeferencing: resampled, and placed with its south-west sample at ``origin_latlon``
    (the window's own south-west corner, local (0, 0), offset from it on that point's UTM grid); refused
    naming --origin where there is none."""
    if origin_latlon is None:
        raise DemError(f"{path}: {what} carries no georeferencing; give the lat/lon of its south-west sample "
                       f"(--origin lat,lon)")
    for cell in (cell_x_m, cell_y_m):
        if not cell > 0:
            raise DemError(f"{path}: DEM cell size must be > 0 m, got {cell}")
    size_x, size_y = (grid.shape[1] - 1) * cell_x_m, (grid.shape[0] - 1) * cell_y_m
    xs, ys = _metric_window(path, size_x, size_y, cell_m, extent_m)
    jj, ii = np.meshgrid(ys / cell_y_m, xs / cell_x_m, indexing="ij")
    heights = ndimage.map_coordinates(grid, [jj, ii], order=1, mode="nearest")
    try:
        lat, lon = LocalUtmFrame(*origin_latlon).to_latlon(xs[0], ys[0])
    except ValueError as exc:
        raise DemError(f"{path}: --origin {origin_latlon[0]},{origin_latlon[1]}: {exc}") from None
    return heights, (float(lat), float(lon)), f"--origin {origin_latlon[0]},{origin_latlon[1]} (its south-west sample)"


def _resample_geographic(path: Path, grid: np.ndarray, lon_first: float, lon_last: float, lat_first: float,
                         lat_last: float, cell_m: float, extent_m: float):
    rows, cols = grid.shape
    centre = ((lat_first + lat_last) / 2.0, (lon_first + lon_last) / 2.0)
    try:
        frame = LocalUtmFrame(*centre)
    except ValueError as exc:
        raise DemError(f"{path}: geographic bounds are not usable: {exc}") from None
    corner_x, corner_y = frame.from_latlon(np.array([lat_first, lat_last, lat_first, lat_last]),
                                           np.array([lon_first, lon_last, lon_last, lon_first]))
    size = min(np.ptp(corner_x), np.ptp(corner_y)) * 0.9  # stay inside the (slightly rotated) DEM footprint
    n = _n_samples(extent_m, size, cell_m)
    offsets = np.arange(n) * cell_m - (n - 1) * cell_m / 2.0
    xx, yy = np.meshgrid(offsets, offsets)
    lat, lon = frame.to_latlon(xx, yy)
    row = (lat - lat_first) / (lat_last - lat_first) * (rows - 1)
    col = (lon - lon_first) / (lon_last - lon_first) * (cols - 1)
    heights = ndimage.map_coordinates(grid, [row, col], order=1, mode="nearest")
    # The Heightmap's origin is its corner; the geographic origin must sit at local (0, 0), so shift.
    origin_lat, origin_lon = frame.to_latlon(offsets[0], offsets[0])
    return heights, (float(origin_lat), float(origin_lon))


def classify(heightmap: Heightmap) -> np.ndarray:
    """Terrain classes of a real DEM: RAMP where the slope exceeds RAMP_SLOPE, ROUGH where the height
    deviates from its 1 m low-pass by more than ROUGH_STD_M (local std), BASE elsewhere."""
    h = heightmap.heights_m.astype(np.float64)
    gy, gx = np.gradient(h, heightmap.cell_m)
    slope = np.hypot(gx, gy)
    detail = h - smooth(h, 1.0, heightmap.cell_m)
    local_std = np.sqrt(np.maximum(smooth(detail ** 2, 1.0, heightmap.cell_m), 0.0))
    classes = np.full(h.shape, TerrainClass.BASE, dtype=np.uint8)
    classes[slope > RAMP_SLOPE] = TerrainClass.RAMP
    classes[local_std > ROUGH_STD_M] = TerrainClass.ROUGH
    return classes


def choose_route(heightmap: Heightmap, headings: int = 16) -> np.ndarray:
    """A straight route through the centre along the heading whose steepest point is gentlest."""
    cx, cy = heightmap.size_x_m / 2.0, heightmap.size_y_m / 2.0
    half = min(cx, cy) - ROUTE_MARGIN_M
    if half <= 5.0:
        half = min(cx, cy) * 0.8
    best, best_slope = None, np.inf
    s = np.linspace(-half, half, 200)
    for heading in np.linspace(0.0, np.pi, headings, endpoint=False):
        x, y = cx + s * np.cos(heading), cy + s * np.sin(heading)
        worst = float(np.nanmax(heightmap.slope_at(x, y)))
        if worst < best_slope:
            best, best_slope = heading, worst
    return np.array([[cx - half * np.cos(best), cy - half * np.sin(best)],
                     [cx + half * np.cos(best), cy + half * np.sin(best)]])
