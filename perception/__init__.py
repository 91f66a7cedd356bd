"""Perception: the paper's multi-layer 2.5D maps from LiDAR scans (paper §3.1)."""
