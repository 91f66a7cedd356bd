"""GeoTIFF elevation models (rasterio), read with their own georeferencing.

A GeoTIFF carries an affine transform (pixel → map coordinates) and, usually, a CRS. What this module
accepts, and why:

- A north-up grid: the transform has no rotation or shear terms (``b = d = 0``); a rotated grid is refused
  (warp it north-up first, e.g. ``gdalwarp``), since the simulator's grid is east/north.
- A projected CRS in metres (a UTM zone, a national grid): the cell size is the transform's pixel size
  (``|a|`` east, ``|e|`` north, exact), and a point's lat/lon comes from the CRS through pyproj. A
  geographic CRS (degrees) is refused with the reason: its cells are not square metres and their size
  varies with latitude — reproject it to the UTM zone it lies in. A projected CRS in other units (US
  survey feet, say) is refused naming the unit.
- No CRS: the file is not georeferenced. Its cell size is still the transform's where it has one
  (rasterio reports the identity transform, with a warning, where it has none); the caller then needs
  the geographic origin from the user (``--origin``) and, for the identity transform, the cell size
  (``--dem-cell-size``).

Heights come from band 1; its nodata value (and any NaN) become NaN, filled by the loader.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

GEOTIFF_SUFFIXES = (".tif", ".tiff")


class GeoTiffError(ValueError):
    """A GeoTIFF that cannot be used; the message names the file and what is wrong with it."""


@dataclass(frozen=True)
class GeoTiffGrid:
    """Band 1 of a GeoTIFF, south row first, and where it lies.

    ``cell_x_m`` / ``cell_y_m``: the pixel size east / north (None where the file has no transform);
    ``crs``: the pyproj CRS (None where the file has none); ``sw_x_m`` / ``sw_y_m``: the map coordinates of
    the south-west pixel's centre in that CRS."""

    heights: np.ndarray
    cell_x_m: float | None
    cell_y_m: float | None
    crs: object | None
    sw_x_m: float
    sw_y_m: float

    @property
    def crs_name(self) -> str:
        if self.crs is None:
            return "no CRS"
        epsg = self.crs.to_epsg()
        return f"EPSG:{epsg}" if epsg is not None else self.crs.name

    def latlon(self, x_m, y_m):
        """(lat, lon) in degrees of map coordinates (x, y) of the grid's CRS; arrays or scalars."""
        from pyproj import Transformer

        lon, lat = Transformer.from_crs(self.crs, "EPSG:4326", always_xy=True).transform(x_m, y_m)
        return lat, lon


def is_geotiff_path(path: str | Path) -> bool:
    return Path(path).suffix.lower() in GEOTIFF_SUFFIXES


def read_geotiff(path: str | Path) -> GeoTiffGrid:
    """Read ``path``; GeoTiffError naming the file where it does not read or is not usable (module docstring)."""
    import rasterio
    from rasterio.errors import NotGeoreferencedWarning, RasterioIOError

    path = Path(path)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NotGeoreferencedWarning)  # told by the identity transform below
            with rasterio.open(path) as src:
                band = src.read(1, masked=True)
                transform, crs = src.transform, src.crs
    except (RasterioIOError, OSError, ValueError) as exc:
        raise GeoTiffError(f"{path}: not a readable GeoTIFF: {exc}") from None
    heights = np.ma.filled(band.astype(np.float64), np.nan)
    if transform.b != 0.0 or transform.d != 0.0:
        raise GeoTiffError(f"{path}: the grid is rotated (transform terms b = {transform.b}, d = {transform.d}); "
                           f"warp it north-up first (e.g. gdalwarp)")
    pyproj_crs = _projected_metres(path, crs) if crs is not None else None
    georeferenced = not transform.is_identity
    if pyproj_crs is not None and not georeferenced:
        raise GeoTiffError(f"{path}: it names a CRS ({pyproj_crs.name}) but has no geotransform (its pixels are not "
                           f"placed in it); write the transform into the file (e.g. gdal_translate -a_ullr)")
    cell_x, cell_y = (abs(transform.a), abs(transform.e)) if georeferenced else (None, None)
    if transform.e < 0.0:  # north-up: the first row is the northernmost; make row 0 the south
        heights = heights[::-1]
    rows, _ = heights.shape
    sw_x = transform.c + transform.a / 2.0
    sw_y = transform.f + transform.e * (rows - 0.5) if transform.e < 0.0 else transform.f + transform.e / 2.0
    return GeoTiffGrid(heights, cell_x, cell_y, pyproj_crs, float(sw_x), float(sw_y))


def _projected_metres(path: Path, crs):
    """The pyproj CRS of a projected CRS in metres; GeoTiffError with the reason for any other."""
    from pyproj import CRS

    try:
        pcrs = CRS.from_wkt(crs.to_wkt())
    except Exception as exc:  # noqa: BLE001 - pyproj's CRSError and friends: a CRS pyproj cannot use
        raise GeoTiffError(f"{path}: its CRS is not one pyproj reads: {exc}") from None
    if pcrs.is_geographic:
        raise GeoTiffError(f"{path}: its CRS {pcrs.name} is geographic (cells in degrees, not metres, their size "
                           f"varying with latitude); reproject it to a projected CRS in metres, e.g. the UTM zone "
                           f"it lies in (gdalwarp -t_srs EPSG:326NN)")
    if not pcrs.is_projected:
        raise GeoTiffError(f"{path}: its CRS {pcrs.name} is not a projected CRS; reproject it to one in metres")
    unit = pcrs.axis_info[0]
    if unit.unit_conversion_factor != 1.0:
        raise GeoTiffError(f"{path}: its CRS {pcrs.name} is in {unit.unit_name}, not metres; reproject it to a "
                           f"projected CRS in metres")
    return pcrs
