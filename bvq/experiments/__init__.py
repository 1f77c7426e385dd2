"""Trials, statistics and figures: the paper's experiments rebuilt from our own runs."""
