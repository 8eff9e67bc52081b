"""Path planning: the paper's problem, its cost and the GSA, CGSA and MFO optimizers."""
