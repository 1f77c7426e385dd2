"""Trials, statistics and figures: the paper's experiments rebuilt from our own runs.

Also :mod:`evaluate` (Q-BV against the classical BV, ``bvq evaluate``) and :mod:`sweep`
(train and evaluate many variants).
"""

MAX_JOBS = 64  #: worker processes a command may ask for; more only thrash a workstation
