"""Coverage planning on a grid and its judgement by the cumulative probability of detection."""
