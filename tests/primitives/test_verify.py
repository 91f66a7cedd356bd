"""The CVODES verifier must fail tampered primitives, naming what is wrong."""


from lab.primitive_build.vehicle_models import make_model
from lab.primitive_build.verify import CvodesVerifier
from tests.primitives.conftest import SMALL


def _keep_straight(small_build):
    lib, report = small_build
    (o,) = [o for o in report.outcomes if o.name == "keep@v=4.00m/s,k=+0.00/m"]
    return lib.states[o.index].copy(), lib.controls[o.index].copy()


def _verifier():
    return CvodesVerifier(make_model("tracked", SMALL), SMALL)


def test_untouched_primitive_passes(small_build):
    states, controls = _keep_straight(small_build)
    check = _verifier().verify(states, controls)
    assert check.ok and check.reason is None and check.max_position_error_m < 1e-6


def test_a_moved_sample_fails_by_its_distance(small_build):
    states, controls = _keep_straight(small_build)
    states[-1, 0] += 0.02  # 2 cm ahead of where the controls lead
    check = _verifier().verify(states, controls)
    assert not check.ok and "position differs by 0.0200 m > 0.01 m" in check.reason


def test_an_out_of_bound_control_fails_by_name(small_build):
    states, controls = _keep_straight(small_build)
    controls[10:12, 0] = 2.0  # a = 2 m/s² > 1.5
    v = _verifier()
    fine = v.integrate(states[0], controls)
    states = fine[::SMALL.solver.verify_fine_steps]  # consistent states: only the bound is wrong
    check = v.verify(states, controls)
    assert not check.ok and check.reason.startswith("bound broken: accel_mps2 2/1.5")


def test_a_jerk_beyond_the_limit_fails_by_name(small_build):
    states, controls = _keep_straight(small_build)
    controls[10:12, 0] = 1.0  # within 1.5 m/s², but a jump of 1.0 m/s² in 0.1 s is 10 m/s³ > 5
    v = _verifier()
    states = v.integrate(states[0], controls)[::SMALL.solver.verify_fine_steps]
    check = v.verify(states, controls)
    assert not check.ok and "jerk of track_accel_left_mps2 10 m/s³ at sample 10" in check.reason


def test_wrong_shapes_are_named(small_build):
    states, controls = _keep_straight(small_build)
    check = _verifier().verify(states[:-1], controls)
    assert not check.ok and "(30, 5)" in check.reason and "(31, 5)" in check.reason
