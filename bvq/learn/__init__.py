"""Tabular Q-learning for the BV decision pipeline: the trainer, its variants, logs and curves.

Modules: :mod:`qlearn` (the training loop), :mod:`learners` (the table's greedy choice and
update, registered for the convergence tests), :mod:`train` (a variant trained into a policy),
:mod:`monitor` (plateau and Q-table stability), :mod:`variants` (named, documented training
set-ups), :mod:`layouts` (disjoint training and evaluation layout-seed ranges), :mod:`trainlog`
(the per-episode CSV), :mod:`curves` (the Figure-1 style PNG).
"""
