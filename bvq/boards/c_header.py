"""The portable C99 core alone (``bvq_policy.h`` + ``bvq_policy.c``), for any microcontroller.

It has no clock of its own: it decides once per ``bvq_decide()`` call. Its ADC and PWM scale
are another board's (``--header-target``), since a table is quantized for one ADC.
"""

from __future__ import annotations

from bvq.boards.base import Board

BOARD = Board(
    name="c-header",
    title="portable C99 core",
    target=None,  # an export takes the pipeline of the board named by header_target
    ticks=False,
    doc="bvq_policy.h/.c only; decides once per call, with another board's ADC and PWM",
)

BOARDS = (BOARD,)
