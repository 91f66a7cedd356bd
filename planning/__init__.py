"""Planning: route following now; the CNN-LSTM, weight learner and primitive planner later (paper §3.2, §4)."""
