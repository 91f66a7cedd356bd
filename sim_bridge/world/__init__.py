"""The pybullet world: the terrain as triangle-mesh tiles, the tracked vehicle and its track drives."""
