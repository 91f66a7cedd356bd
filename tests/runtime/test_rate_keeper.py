"""The rate keeper on a simulated clock: absolute deadlines, overruns counted, resync after a long stall."""

import pytest

from foundation.realtime.rate_keeper import RateKeeper

pytestmark = pytest.mark.exclusive  # run alone (tests/exclusive_lock.py): a real sleep measured against the clock


class FakeClock:
    def __init__(self):
        self.now = 1_000_000_000

    def __call__(self) -> int:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.now += int(round(seconds * 1e9))


def test_deadlines_do_not_drift_with_the_work():
    c = FakeClock()
    rk = RateKeeper(10_000_000, clock=c, sleep=c.sleep)  # 100 Hz
    start = c.now
    for k in range(1, 101):
        c.now += 3_000_000  # 3 ms of work each cycle
        assert rk.keep_time() is False
    assert c.now == start + 100 * 10_000_000  # exactly 100 periods: 1 s
    assert rk.overruns == 0 and max(rk.period_errors_ns) == 0


def test_an_overrun_is_counted_and_flags_lagging():
    c = FakeClock()
    rk = RateKeeper(10_000_000, clock=c, sleep=c.sleep)
    c.now += 4_000_000
    rk.keep_time()  # wakes at +10 ms
    c.now += 14_000_000  # a 14 ms cycle: 4 ms past the +20 ms deadline
    assert rk.keep_time() is True and rk.lagging and rk.overruns == 1
    c.now += 1_000_000
    assert rk.keep_time() is False  # the next deadline (+30 ms) is still ahead: caught up without a burst
    assert c.now == 1_000_000_000 + 30_000_000


def test_a_long_stall_resyncs_instead_of_bursting():
    c = FakeClock()
    rk = RateKeeper(10_000_000, clock=c, sleep=c.sleep, resync_periods=5)
    c.now += 200_000_000  # stalled 200 ms = 20 periods > 5
    assert rk.keep_time() is True and rk.resyncs == 1
    stalled_at = c.now
    c.now += 1_000_000
    rk.keep_time()
    assert c.now == stalled_at + 10_000_000  # one period after the stall, not back-to-back catch-up cycles


def test_period_must_be_positive():
    with pytest.raises(ValueError, match="period must be > 0 ns, got 0"):
        RateKeeper(0)


def test_the_process_age_counts_from_the_process_start():
    import subprocess
    import sys

    from foundation.realtime.process_clock import process_age_s

    age = process_age_s()
    assert age is not None and age > 0.0  # this test process started before this line
    out = subprocess.run([sys.executable, "-c", "import time; time.sleep(0.3); "
                          "from foundation.realtime.process_clock import process_age_s; print(process_age_s())"],
                         capture_output=True, text=True, check=True).stdout
    assert 0.3 <= float(out) < 5.0  # the sleep and the interpreter's start, to the 10 ms clock tick
