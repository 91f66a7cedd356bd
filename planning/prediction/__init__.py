"""Human-like cognition (paper §3.2): the CNN-LSTM that predicts the 6 s trajectory a person would drive."""
