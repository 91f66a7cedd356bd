"""Perception maps after the fact: rebuilding a recorded scan's maps and rendering them (matplotlib)."""
