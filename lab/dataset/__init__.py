"""Training datasets from MANNED driving logs (paper §3.2, §5.2): map stacks, the future, cluster labels."""
