"""The global route: GPX / CSV route files in WGS84, projected into the local UTM frame (docs/design.md §4)."""

from planning.route.global_route import GlobalRoute
from planning.route.route_checks import RouteFileError
from planning.route.route_file import DEFAULT_MAX_SEGMENT_M, load_route, write_gpx

__all__ = ["DEFAULT_MAX_SEGMENT_M", "GlobalRoute", "RouteFileError", "load_route", "write_gpx"]
