"""The six scenario generators of the paper (base, ramp, cross, long_curve, undulate, rough)."""
