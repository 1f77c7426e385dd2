"""The board registry: one module per board, found by looking, never listed by hand.

Every module of this package that defines ``BOARDS`` (a tuple of :class:`~bvq.boards.base.Board`)
adds its boards; so does any installed package that names such a module in the ``bvq.boards``
entry-point group (``[project.entry-points."bvq.boards"] myboard = "mypkg.myboard"``). Adding a
board is one module (and its templates, if it needs new ones): nothing else lists boards. This is
the only place that resolves a board name; an unknown name is an error, never a fall-through.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys
from functools import lru_cache
from importlib.metadata import entry_points

from bvq.boards.base import Board, BoardOptions, Build, CoreCompiler, Emulator, Mcu, NvStore, Upload
from bvq.errors import BvqError
from bvq.pipeline.targets import Target

__all__ = ["Board", "BoardOptions", "Build", "CoreCompiler", "Emulator", "Mcu", "NvStore", "Upload", "BARE_CORE", "DEFAULT_BOARD",
           "all_boards", "get_board", "names", "target_of"]

#: The board of the shipped robot: what a command uses when nothing names one.
DEFAULT_BOARD = "arduino-mega"
#: The board that is the portable core alone (no MCU, no loop): what verify compiles everywhere.
BARE_CORE = "c-header"
#: Modules of this package that hold shared code, not boards.
_HELPERS = {"base", "avr", "upload"}
ENTRY_POINT_GROUP = "bvq.boards"


def _from_module(module, where: str) -> list[Board]:
    boards = getattr(module, "BOARDS", None)
    if not isinstance(boards, tuple) or not all(isinstance(b, Board) for b in boards):
        raise BvqError(f"board module {where} must define BOARDS, a tuple of bvq.boards.base.Board")
    return list(boards)


def plugin_modules(package, helpers: set[str], group: str, what: str, plugins=None) -> list[tuple[str, object]]:
    """(where, module) of every module of ``package`` but ``helpers``, then of every entry point of
    ``group`` (``plugins``: the entry points to load instead of the installed ones, for tests); a
    broken one is a BvqError naming the ``what`` plugin. The board registry and the runner registry
    (:mod:`bvq.verify.runners`) find their parts so."""
    found = []
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda m: m.name):
        if info.name not in helpers:
            found.append((info.name, importlib.import_module(f"{package.__name__}.{info.name}")))
    for ep in (entry_points(group=group) if plugins is None else plugins):
        try:
            module = ep.load()
        except Exception as e:  # a broken plugin names itself instead of crashing every command
            raise BvqError(f"{what} plugin {ep.name!r} ({ep.value}) does not load: {e}") from None
        found.append((f"{ep.name} ({ep.value})", module))
    return found


def discover(plugins=None) -> dict[str, Board]:
    """Name -> board, from this package's modules and then the entry points (``plugins``:
    the entry points to load instead of the installed ones, for tests)."""
    found = [b for where, m in plugin_modules(sys.modules[__name__], _HELPERS, ENTRY_POINT_GROUP, "board", plugins)
             for b in _from_module(m, where)]
    out: dict[str, Board] = {}
    for b in sorted(found, key=lambda b: b.name):
        if b.name in out:
            raise BvqError(f"two boards are named {b.name!r}")
        out[b.name] = b
    return out


@lru_cache(maxsize=1)
def _registry() -> dict[str, Board]:
    return discover()


def all_boards() -> tuple[Board, ...]:
    return tuple(_registry().values())


def names(where=None) -> tuple[str, ...]:
    """Board names, optionally only those for which ``where(board)`` holds (for CLI choices)."""
    return tuple(b.name for b in all_boards() if where is None or where(b))


def get_board(name: str) -> Board:
    try:
        return _registry()[name]
    except (KeyError, TypeError):
        raise BvqError(f"unknown board {name!r} (choose from {', '.join(names())})") from None


def target_of(name: str) -> Target:
    """The ADC/PWM/clock facts of a board that has its own (what a simulator or a pipeline needs)."""
    board = get_board(name)
    if board.target is None:
        raise BvqError(f"board {name!r} has no ADC of its own (choose from {', '.join(names(lambda b: b.target))})")
    return board.target
