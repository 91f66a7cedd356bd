"""Geodesy: the world frame is UTM (east, north, up) with a local origin (DESIGN §4)."""

from vehicle.geo.local_utm import LocalUtmFrame

__all__ = ["LocalUtmFrame"]
