"""Geodesy: the world frame is UTM (east, north, up) with a local origin (docs/design.md §4)."""

from foundation.geo.local_utm import LocalUtmFrame

__all__ = ["LocalUtmFrame"]
