"""CSV route files: a header row naming a latitude and a longitude column, then one point per row.

Comma-separated, UTF-8 (a byte-order mark is accepted). Header names are matched case-insensitively:
latitude = lat, latitude, lat_deg, latitude_deg; longitude = lon, long, lng, longitude, lon_deg,
longitude_deg. Other columns (name, ele, …) are ignored. Blank lines and lines starting with '#' are
skipped anywhere. Every error names the file line (1-based, as an editor shows it).
"""

from __future__ import annotations

import csv
from pathlib import Path

from planning.route.route_checks import RouteFileError, RoutePoints

LATITUDE_NAMES = ("lat", "latitude", "lat_deg", "latitude_deg")
LONGITUDE_NAMES = ("lon", "long", "lng", "longitude", "lon_deg", "longitude_deg")


def read_csv_points(path: Path) -> RoutePoints:
    out = RoutePoints(path.stem)
    try:
        with open(path, encoding="utf-8-sig", newline="") as f:
            lat_col = lon_col = None
            reader = csv.reader(f, strict=True)
            start = 1  # the file line a row starts on (a quoted field may span lines)
            for row in reader:
                line, start = start, reader.line_num + 1
                if not row or not "".join(row).strip() or row[0].lstrip().startswith("#"):
                    continue
                if lat_col is None:
                    lat_col, lon_col = _header(path, line, row)
                    continue
                if len(row) <= max(lat_col, lon_col):
                    raise RouteFileError(path, f"{len(row)} fields, the header has the latitude in column "
                                               f"{lat_col + 1} and the longitude in column {lon_col + 1}", line)
                out.append(_number(path, line, row[lat_col], "latitude"),
                           _number(path, line, row[lon_col], "longitude"), f"line {line}", line)
    except UnicodeDecodeError as e:
        raise RouteFileError(path, f"not UTF-8 text ({e.reason} at byte {e.start})") from None
    except csv.Error as e:
        raise RouteFileError(path, f"malformed CSV: {e}", reader.line_num) from None
    if lat_col is None:
        raise RouteFileError(path, "empty: no header row with latitude and longitude columns")
    if not len(out):
        raise RouteFileError(path, "holds a header but no points")
    return out


def _header(path: Path, line: int, row: list[str]) -> tuple[int, int]:
    names = [c.strip().lower() for c in row]
    lat = [i for i, n in enumerate(names) if n in LATITUDE_NAMES]
    lon = [i for i, n in enumerate(names) if n in LONGITUDE_NAMES]
    for found, what, allowed in ((lat, "latitude", LATITUDE_NAMES), (lon, "longitude", LONGITUDE_NAMES)):
        if not found:
            raise RouteFileError(path, f"header {row} has no {what} column (one of {', '.join(allowed)})", line)
        if len(found) > 1:
            raise RouteFileError(path, f"header {row} has {len(found)} {what} columns "
                                       f"({', '.join(row[i].strip() for i in found)}); keep one", line)
    return lat[0], lon[0]


def _number(path: Path, line: int, text: str, what: str) -> float:
    try:
        return float(text.strip())
    except ValueError:
        raise RouteFileError(path, f"{what} {text!r} is not a number", line) from None
