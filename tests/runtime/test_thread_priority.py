"""lower_current_thread_priority: the calling thread's nice value only, never the process's."""

import os
import sys
import threading
import time

import pytest

from foundation.realtime.thread_priority import BACKGROUND_NICE_INCREMENT, MAX_NICE, lower_current_thread_priority

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="per-thread nice values are Linux's")


def current_thread_nice() -> int:
    return os.getpriority(os.PRIO_PROCESS, threading.get_native_id())


def _in_thread(fn):
    box = {}
    t = threading.Thread(target=lambda: box.update(value=fn()))
    t.start()
    t.join()
    return box["value"]


def test_a_thread_lowers_itself_and_not_the_process():
    base = current_thread_nice()
    got = _in_thread(lambda: (lower_current_thread_priority(), current_thread_nice()))
    expected = min(MAX_NICE, base + BACKGROUND_NICE_INCREMENT)  # 0 + 10 = 10 from a default shell
    assert got == (expected, expected)
    assert current_thread_nice() == base  # the caller's thread (and so the loop's) is untouched
    assert os.getpriority(os.PRIO_PROCESS, 0) == base


def test_the_value_is_capped_at_19():
    assert _in_thread(lambda: (lower_current_thread_priority(15), lower_current_thread_priority(15))) == (
        min(MAX_NICE, current_thread_nice() + 15), MAX_NICE)  # 0 + 15 = 15, then 30 -> 19


def test_the_weight_learner_thread_runs_lowered():
    from planning.weights.weight_config import WeightConfig
    from planning.weights.weight_learner import WeightLearner

    learner = WeightLearner(WeightConfig(), threaded=True)
    try:
        tid = learner._thread.native_id
        for _ in range(100):  # the thread lowers itself as it starts (within 1 s)
            if os.getpriority(os.PRIO_PROCESS, tid) != current_thread_nice():
                break
            time.sleep(0.01)
        assert os.getpriority(os.PRIO_PROCESS, tid) == min(MAX_NICE, current_thread_nice() + BACKGROUND_NICE_INCREMENT)
    finally:
        learner.close()


def test_a_negative_increment_is_refused():
    with pytest.raises(ValueError, match="increment must be >= 0"):
        lower_current_thread_priority(-1)
