"""`offroad primitives build --ray`: one Ray task per speed bin, the same library as one process builds."""

import numpy as np

from lab.primitive_build.build import build_library
from tests.primitives.conftest import SMALL


def test_a_primitive_build_on_ray_local_mode_is_the_single_process_build(small_build):
    lib1, report1 = small_build  # SMALL in this process (tests/primitives/conftest.py)
    lib2, report2 = build_library("tracked", SMALL, workers=2, progress=False, ray_address="local")
    for name in ("states", "controls", "start_bin", "end_bin", "behaviour", "feasible"):
        np.testing.assert_array_equal(getattr(lib1, name), getattr(lib2, name), err_msg=name)  # every bit, NaN == NaN
    assert [(o.name, o.status) for o in report1.outcomes] == [(o.name, o.status) for o in report2.outcomes]
    assert len(report2.outcomes) == 24  # 2 speeds × 2 curvatures × 6 behaviours, solved on Ray
