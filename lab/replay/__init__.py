"""Replay: the planning stack on recorded maps and states (the paper's offline comparison on its rosbags)."""
