"""Per-cell terrain classes.

The simulated human keeps hidden preference weights per terrain class (docs/design.md §6); its default
table is the paper's per-scenario weight table (paper Table "optimal human-like weight"), so the
classes are the paper's six scenario kinds.
"""

from enum import IntEnum


class TerrainClass(IntEnum):
    BASE = 0        # flat track / firm sand
    RAMP = 1        # steep natural slope
    CROSS = 2       # unstructured intersection
    LONG_CURVE = 3  # raised road bed and its embankments
    UNDULATE = 4    # dune waves
    ROUGH = 5       # high-frequency roughness
