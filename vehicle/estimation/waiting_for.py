"""What an estimator that has not initialised waits for, in plain words for the log, the stop reason and a
person at the vehicle.

Initialisation (state_estimator.py) needs a usable GNSS fix and a heading to go with it. Without either it
would only say initialised=False; a vehicle with GNSS alone and no INS then stands still with no hint that
it starts once it drives (its heading is the course over ground above ``cog_min_speed_mps``). The text
names each missing part and what the latest input showed, e.g.

    waiting for: GNSS fix with ≥ 4 satellites (last epoch: fix type 1, 3 satellites); heading (HDT/THS,
    or course over ground above 1.0 m/s; ground speed 0.20 m/s)
"""

from __future__ import annotations

import math

from foundation.rates import NS_PER_S
from vehicle.estimation.estimator_config import EstimatorConfig
from vehicle.estimation.estimator_inputs import AttitudeSample, GnssFix, HeadingSample

_SOURCE_WORDS = {"attitude": "INS attitude", "gnss_heading": "HDT/THS"}


def _fresh(sample, now_ns: int, lag_ns: int) -> bool:
    return sample is not None and now_ns - sample.stamp_ns <= lag_ns


def _either(words: list[str]) -> str:
    """"a", "a or b", "a, b, or c"."""
    if len(words) <= 2:
        return " or ".join(words)
    return ", ".join(words[:-1]) + ", or " + words[-1]


def waiting_for(cfg: EstimatorConfig, now_ns: int, *, last_fix: GnssFix | None, last_usable_fix_ns: int | None,
                attitude: AttitudeSample | None, heading: HeadingSample | None) -> str:
    """The sentence for an estimator not yet initialised at ``now_ns``. A fix counts as at hand for
    ``gnss_outage_s``, an attitude or a GNSS heading for ``max_sample_lag_s`` (what initialisation
    pairs with a fix)."""
    lag_ns = int(cfg.max_sample_lag_s * NS_PER_S)
    parts = []
    fix_recent = last_fix is not None and now_ns - last_fix.stamp_ns <= cfg.gnss_outage_s * NS_PER_S
    if last_usable_fix_ns is None or now_ns - last_usable_fix_ns > cfg.gnss_outage_s * NS_PER_S:
        text = f"GNSS fix with ≥ {cfg.min_satellites} satellites"
        if tuple(cfg.accepted_fix_types) != (1, 2, 4, 5):
            text += f" of fix type {_either([str(t) for t in cfg.accepted_fix_types])}"
        if last_fix is None:
            text += " (none received)"
        elif last_fix.fix_type == 0:
            text += " (last epoch: no fix)"
        else:
            text += f" (last epoch: fix type {last_fix.fix_type}, {last_fix.satellites} satellites)"
        parts.append(text)
    sources = cfg.initial_heading_sources
    speed = last_fix.ground_speed_mps if fix_recent else math.nan
    have_heading = (("attitude" in sources and _fresh(attitude, now_ns, lag_ns))
                    or ("gnss_heading" in sources and _fresh(heading, now_ns, lag_ns))
                    or ("course_over_ground" in sources and math.isfinite(speed) and speed >= cfg.cog_min_speed_mps))
    if not have_heading:
        words = [_SOURCE_WORDS[s] if s in _SOURCE_WORDS else f"course over ground above {cfg.cog_min_speed_mps:.1f} m/s"
                 for s in sources]
        text = f"heading ({_either(words)}"
        if "course_over_ground" in sources and fix_recent:
            text += f"; ground speed {speed:.2f} m/s" if math.isfinite(speed) else "; no ground velocity reported"
        parts.append(text + ")")
    if not parts:
        parts.append("the next usable GNSS fix to pair with the heading")
    return "waiting for: " + "; ".join(parts)
