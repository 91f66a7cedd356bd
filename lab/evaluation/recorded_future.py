"""The recorded future in place of the CNN-LSTM's prediction — an evaluation instrument, never onboard.

``offroad replay --predictor recorded`` and ``offroad eval … --predictor recorded`` give the weight learner
the 6 s the human actually drove from each map stack instead of what the network predicts: the estimator's
track of the run, H = 60 points every 0.1 s in the stack's ego frame — the future the network is trained on
(lab/dataset/dataset_builder.py builds it the same way). A learner that does no better with it than
with the prediction is not bounded by the prediction (docs/weights.md). Where the track does not
reach 6 s beyond a stack (the run's last seconds, or a gap in the estimator's health) there is no prediction,
as when the network's T stacks are not filled yet.

It answers StreamingPredictor's interface (``config.channels``, ``reset``, ``step``) so the planner's chain
is the onboard one but for the prediction.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from lab.dataset.ego_frame import track_window, world_to_ego
from lab.dataset.run_reader import read_run

HORIZON_STEPS, STEP_NS = 60, 100_000_000  # the dataset's and the network's: 6 s every 0.1 s


class RecordedFuture:
    config = SimpleNamespace(channels=("elevation_m",))  # the chain stacks one layer it never reads

    def __init__(self, files):
        rec = read_run(files)
        self._stamp_ns, self._track = rec.track_stamp_ns, rec.track
        self._pose = {int(s): tuple(p) for s, p in zip(rec.frame_stamp_ns, rec.frame_pose)}
        self._offsets_ns = np.arange(1, HORIZON_STEPS + 1, dtype=np.int64) * STEP_NS
        self.missing = 0  # stacks without a recorded 6 s future (or not recorded as a map stack)

    def reset(self) -> None:
        pass  # no history to forget

    def step(self, maps: np.ndarray, now_ns: int) -> np.ndarray | None:
        """(H, 2) the driven future in the ego frame of the stack stamped ``now_ns``, or None."""
        pose = self._pose.get(int(now_ns))
        future = None if pose is None else track_window(self._stamp_ns, self._track, int(now_ns) + self._offsets_ns)
        if future is None:
            self.missing += 1
            return None
        return world_to_ego(future[:, :2], pose)
