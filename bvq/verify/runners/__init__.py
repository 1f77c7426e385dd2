"""The runner registry: one runner per execution kind, one builder per build kind, found by looking.

Every module of this package but ``base`` defines ``RUNNERS`` (a tuple of
:class:`~bvq.verify.runners.base.Runner`) and/or ``BUILDERS`` (of
:class:`~bvq.verify.runners.base.Builder`); so does any installed package that names such a module
in the ``bvq.runners`` entry-point group, as a board plugin names its board in ``bvq.boards``. A
board names its runner by ``Emulator.kind`` and its builder by ``Build.kind``; this is the only
place that resolves a kind, and an unknown one is an error naming the board.
"""

from __future__ import annotations

import sys
from functools import lru_cache
from typing import NamedTuple

from bvq.boards import Board, plugin_modules
from bvq.errors import BvqError
from bvq.verify.runners.base import Builder, Run, Runner, no_cycles

__all__ = ["Builder", "Run", "Runner", "builder_for", "discover", "host_runner", "no_cycles", "runner_for"]

ENTRY_POINT_GROUP = "bvq.runners"
#: the kind of the runner that builds and runs the core on this machine (no board names it)
HOST = "host"


class Registry(NamedTuple):
    runners: dict[str, Runner]
    builders: dict[str, Builder]


def _parts(module, where: str) -> list[Runner | Builder]:
    parts = [*getattr(module, "RUNNERS", ()), *getattr(module, "BUILDERS", ())]
    if not parts or not all(isinstance(x, (Runner, Builder)) and x.kind for x in parts):
        raise BvqError(f"runner module {where} must define RUNNERS or BUILDERS, tuples of "
                       "bvq.verify.runners.base.Runner / Builder with a kind")
    return parts


def discover(plugins=None) -> Registry:
    """Kind -> runner and kind -> builder, from this package's modules and then the entry points
    (``plugins``: the entry points to load instead of the installed ones, for tests)."""
    reg = Registry({}, {})
    for where, module in plugin_modules(sys.modules[__name__], {"base"}, ENTRY_POINT_GROUP, "runner", plugins):
        for x in _parts(module, where):
            table = reg.runners if isinstance(x, Runner) else reg.builders
            if x.kind in table:
                raise BvqError(f"two {'runners' if table is reg.runners else 'builders'} are of kind {x.kind!r}")
            table[x.kind] = x
    return reg


@lru_cache(maxsize=1)
def _registry() -> Registry:
    return discover()


def runner_for(board: Board) -> Runner:
    """The runner of the board's emulator."""
    if board.emulator is None:
        raise BvqError(f"{board.name} has no emulator to run firmware in")
    return _lookup(_registry().runners, board.emulator.kind, board, "runner for emulator")


def builder_for(board: Board) -> Builder:
    """The builder of the board's build recipe."""
    if board.build is None:
        raise BvqError(f"{board.name} has no build of its own")
    return _lookup(_registry().builders, board.build.kind, board, "builder for build")


def host_runner() -> Runner:
    """The runner of this machine's gcc."""
    return _registry().runners[HOST]


def _lookup(table: dict, kind: str, board: Board, what: str):
    try:
        return table[kind]
    except KeyError:
        raise BvqError(f"{board.name}: no {what} kind {kind!r}") from None
