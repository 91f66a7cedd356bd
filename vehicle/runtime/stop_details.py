"""Why a required input is stale, why the estimator is unhealthy: the words the safety gate adds to a stop.

A stop reason of "inputs stale or invalid" alone sends whoever reads the log to the raw CAN trace; with
the message, its age and its limit ("IMU_RATES 41 ms old (limit 30 ms)") the log says which ECU or
which host stalled. Computed only on a cycle whose flag is already down, so a healthy cycle pays nothing.
"""

from __future__ import annotations

from collections.abc import Iterable

from vehicle.can_io.rx_validator import RxValidator
from vehicle.estimation import EstimatorConfig, EstimatorOutput

NS_PER_MS = 1_000_000


def stale_inputs_detail(rx: RxValidator, names: Iterable[str], now_ns: int, imu_attitude=None) -> str:
    """Each of ``names`` that is not fresh at ``now_ns``: never received, stamped after now, or its age
    and timeout in ms, and an IMU attitude still settling ("" where all are fresh)."""
    parts = []
    if imu_attitude is not None and not imu_attitude.settled:
        parts.append(f"attitude from the IMU settling ({imu_attitude.samples} samples)")
    for name in names:
        if rx.is_fresh(name, now_ns):
            continue
        age_ns = rx.age_ns(name, now_ns)
        if age_ns is None:
            parts.append(f"{name} never received")
        elif age_ns < 0:
            parts.append(f"{name} received {-age_ns / NS_PER_MS:.0f} ms after now")
        else:
            parts.append(f"{name} {age_ns / NS_PER_MS:.0f} ms old (limit {rx.timeout_ns[name] / NS_PER_MS:.0f} ms)")
    return ", ".join(parts)


def unhealthy_estimator_detail(est: EstimatorOutput, config: EstimatorConfig) -> str:
    """Why ``est.healthy`` is False: not initialised, stale sensors, no GNSS fix for the outage time, a
    position 1σ above the limit ("" where it is healthy)."""
    if est.healthy:
        return ""
    if not est.initialised:
        return f"not initialised ({est.waiting_for or 'no good GNSS fix with a heading yet'})"
    parts = []
    if est.stale_sensors:
        parts.append("stale: " + ", ".join(est.stale_sensors))
    if est.degraded:
        parts.append(f"no GNSS fix accepted for {config.gnss_outage_s:g} s")
    if est.position_std_m > config.max_position_std_m:
        parts.append(f"position 1σ {est.position_std_m:.2f} m > {config.max_position_std_m:g} m")
    return "; ".join(parts)


def stale_plan_detail(plan_stamp_ns: int | None, stale_after_ns: int, tracker_reason: str | None,
                      now_ns: int) -> str:
    """Why the plan does not count as fresh: none yet, the newest one's age against its limit, and what
    the tracker refused ("" where neither applies). "plan stale" alone cannot tell a planner that fell
    behind (a stalled host, a slow cycle) from a tracker that gave up on a fresh plan (the pose too far
    from it)."""
    parts = []
    if plan_stamp_ns is None:
        parts.append("no plan yet")
    elif now_ns - plan_stamp_ns > stale_after_ns:
        parts.append(f"newest plan {(now_ns - plan_stamp_ns) / NS_PER_MS:.0f} ms old "
                     f"(limit {stale_after_ns / NS_PER_MS:.0f} ms)")
    if tracker_reason:
        parts.append(f"tracker: {tracker_reason}")
    return "; ".join(parts)
