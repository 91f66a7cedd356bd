"""What the simulator records: the vehicle's sensor channels and, separately, ground truth."""
