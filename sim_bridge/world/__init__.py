"""The pybullet world: tiled heightfield terrain and the tracked vehicle."""
