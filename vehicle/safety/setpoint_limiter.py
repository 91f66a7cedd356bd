"""The gate's hard caps on the track-speed setpoint: speed, track-speed difference, accel, jerk.

The static caps define a convex set C of (v_l, v_r): |v_l|, |v_r| ≤ T (max_track_speed), |v_r − v_l| ≤
D (max_track_speed_difference), |v_l + v_r| / 2 ≤ S (max_speed). Each cycle, from the last output p
(always in C) and its last step Δ_prev:

1. project the request q into C: clip each track to ±T; shrink the difference toward the mean to D
   (stays in the box: a convex combination of box points); scale both toward 0 so the mean is ≤ S
   (0 is in C, the box and the difference bound survive the scaling).
2. step Δ* = q_C − p, clipped per track to the accel box |Δ| ≤ a·dt intersected with the jerk box
   |Δ − Δ_prev| ≤ j·dt², then to the interval between 0 and Δ* — the setpoint never moves past the
   request nor away from it (a jerk-limited clamp without look-ahead would overshoot a step request:
   a step to 0 would end in reverse). If p + Δ is in C, that is the output.
3. otherwise (the rectangle between p and q_C reaches outside C) the caps win over the jerk cap:
   output p + λ Δ* with λ = min(1, a·dt / max|Δ*|) — on the segment from p to q_C, so in C by
   convexity, and within the accel box.

So, always: the output is finite, in C, and differs from p by at most a·dt per track. Jerk is capped
for requests that are themselves jerk-limited (the retimer's: they pass unchanged); for others it
yields where holding it would overshoot the request, move away from it or leave C — the arrival or
the reversal then takes its accel step at once. Each yield is counted (``jerk_yields``).
Priorities: speed and difference caps > accel cap > never overshooting the request > jerk cap.
"""

from __future__ import annotations

from dataclasses import dataclass

from foundation.vehicle_config import VehicleLimits

# A request changed by less than this is "unchanged" for the REQUEST_LIMITED report (float noise of
# ruckig's own jerk-limited profile must not raise a fault every cycle).
REPORT_TOLERANCE_MPS = 1e-6


@dataclass(frozen=True)
class LimitedSetpoint:
    left_mps: float
    right_mps: float
    limited: bool  # the request was changed by more than REPORT_TOLERANCE_MPS
    jerk_yield: bool  # the jerk cap yielded (step 2's interval clip or step 3)


class SetpointLimiter:
    """Holds the last output and step; ``limit(left, right)`` needs finite arguments (the gate checks)."""

    def __init__(self, limits: VehicleLimits, cycle_s: float):
        self.track_cap = limits.max_track_speed_mps
        self.difference_cap = limits.max_track_speed_difference_mps
        self.speed_cap = limits.max_speed_mps
        self.step_cap = limits.max_accel_mps2 * cycle_s
        self.jerk_step_cap = limits.max_jerk_mps3 * cycle_s * cycle_s
        self.cycle_s = cycle_s
        self.jerk_yields = 0
        self.reset()

    def reset(self) -> None:
        """Back to standstill: output (0, 0), no acceleration."""
        self.setpoint = (0.0, 0.0)
        self.last_step = (0.0, 0.0)

    @property
    def acceleration_mps2(self) -> tuple[float, float]:
        """The acceleration of the last output step."""
        return self.last_step[0] / self.cycle_s, self.last_step[1] / self.cycle_s

    def project(self, left: float, right: float) -> tuple[float, float]:
        """Step 1: the request moved into C."""
        t, d, s = self.track_cap, self.difference_cap, self.speed_cap
        left, right = max(-t, min(t, left)), max(-t, min(t, right))
        mean = 0.5 * (left + right)
        if right - left > d:
            left, right = mean - 0.5 * d, mean + 0.5 * d
        elif left - right > d:
            left, right = mean + 0.5 * d, mean - 0.5 * d
        if abs(mean) > s:
            k = s / abs(mean)
            left, right = left * k, right * k
        return left, right

    def contains(self, left: float, right: float) -> bool:
        return (abs(left) <= self.track_cap and abs(right) <= self.track_cap
                and abs(right - left) <= self.difference_cap and abs(0.5 * (left + right)) <= self.speed_cap)

    def limit(self, left: float, right: float) -> LimitedSetpoint:
        q = self.project(left, right)
        p, prev = self.setpoint, self.last_step
        want = (q[0] - p[0], q[1] - p[1])
        jerk_limited = tuple(_clip(w, max(-self.step_cap, b - self.jerk_step_cap),
                                   min(self.step_cap, b + self.jerk_step_cap)) for w, b in zip(want, prev))
        step = tuple(max(min(0.0, w), min(max(0.0, w), x)) for w, x in zip(want, jerk_limited))
        out = (p[0] + step[0], p[1] + step[1])
        inside = self.contains(*out)
        jerk_yield = step != jerk_limited or not inside
        if jerk_yield:
            self.jerk_yields += 1
        if not inside:
            peak = max(abs(want[0]), abs(want[1]))
            lam = 1.0 if peak <= self.step_cap else self.step_cap / peak
            out = (p[0] + lam * want[0], p[1] + lam * want[1])
            # In C up to rounding; the per-track clip is a contraction (keeps the difference bound).
            out = (max(-self.track_cap, min(self.track_cap, out[0])), max(-self.track_cap, min(self.track_cap, out[1])))
        self.last_step = (out[0] - p[0], out[1] - p[1])
        self.setpoint = out
        limited = abs(out[0] - left) > REPORT_TOLERANCE_MPS or abs(out[1] - right) > REPORT_TOLERANCE_MPS
        return LimitedSetpoint(out[0], out[1], limited, jerk_yield)


def _clip(value: float, lo: float, hi: float) -> float:
    if lo > hi:  # only by rounding (|Δ_prev| ≤ a·dt): take the accel bound nearest to Δ_prev
        lo = hi = max(lo, min(hi, value))
    return max(lo, min(hi, value))
