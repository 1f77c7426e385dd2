"""The C twin of the board's learner (:mod:`bvq.pipeline.learner`): ``bvq_learn.h`` and
``bvq_learn.c``, rendered from one :class:`~bvq.pipeline.learner.LearnParams`.

``bvq export --online-learning`` ships it beside the core, whose tick runs it
(``stages/bvq_online.h.j2``); ``bvq verify --online-learning`` (:mod:`bvq.verify.learncheck`) proves it
computes what the Python learner does.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

from bvq.codegen import cemit, render
from bvq.errors import BvqError
from bvq.pipeline import learner as fx

#: the C's integer widths bound each field (the state index is int16 with -1 for "none")
LIMITS = {
    "n_states": (1, 32767), "n_actions": (1, 255), "alpha_shift": (0, 15), "gamma_q15": (0, 32767),
    "eps_q16": (0, 65535), "r_step": (fx.Q_MIN, fx.Q_MAX), "r_contact": (fx.Q_MIN, fx.Q_MAX),
    "r_arrive": (fx.Q_MIN, fx.Q_MAX), "prog_k": (0, 255), "prog_shift": (0, 15), "init_k": (0, fx.Q_MAX // 127),
    "table": (0, 1),
}
MAX_Q = 32767  #: table entries: the flat index is a uint16 and the table's bytes fit an int16


def check(p: fx.LearnParams) -> None:
    """Refuse what the C cannot hold, with the field's name and range."""
    for f in fields(p):
        v = getattr(p, f.name)
        lo, hi = LIMITS[f.name]
        if not isinstance(v, int) or isinstance(v, bool) or not lo <= v <= hi:
            raise BvqError(f"online learning: {f.name} must be an integer in {lo}..{hi}, got {v!r}")
    if p.n_states * p.n_actions > MAX_Q:
        raise BvqError(f"online learning: {p.n_states} states x {p.n_actions} actions is over {MAX_Q} "
                       "table entries for the C learner")


def learn_context(p: fx.LearnParams, q8_in_flash: bool = False) -> dict[str, Any]:
    """What the templates print for ``p``: the parameters and their meaning in words.
    ``q8_in_flash``: the start table is the core's ``bvq_q`` (PROGMEM on an AVR)."""
    check(p)
    return {
        "p": p,
        "q8_in_flash": q8_in_flash,
        "n_q": p.n_states * p.n_actions,
        "rng_seed": f"0x{fx.RNG_SEED:08X}UL",
        "alpha_doc": f" = {2.0 ** -p.alpha_shift:g}",
        "gamma_doc": f" = {p.gamma_q15 / 32768:.4g}",
        "eps_doc": f" = {p.eps_q16 / 65536:.4g}",
        "define": cemit.c_define,
    }


def render_learn(p: fx.LearnParams, q8_in_flash: bool = False) -> dict[str, str]:
    """``{"bvq_learn.h": text, "bvq_learn.c": text}`` for ``p``."""
    ctx = learn_context(p, q8_in_flash)
    return {name: render.render(name + ".j2", ctx) for name in ("bvq_learn.h", "bvq_learn.c")}
