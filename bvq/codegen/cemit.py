"""Small C-emitting helpers: every piece of C the templates print from numbers comes from here.

Each helper returns plain text and shows the exact C in its doctest, so a reader can check
the generator without running it.
"""

from __future__ import annotations

import re
import textwrap
from itertools import combinations
from typing import Iterable, Sequence

from bvq.errors import BvqError

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
#: C99 keywords (plus the C++ ones an .ino file meets): never valid as a sketch or symbol name.
C_KEYWORDS = frozenset(
    "auto break case char const continue default do double else enum extern float for goto if "
    "inline int long register restrict return short signed sizeof static struct switch typedef "
    "union unsigned void volatile while _Bool _Complex _Imaginary bool class delete friend new "
    "operator private protected public template this throw try catch virtual namespace using".split()
)


def c_ident(name: str, what: str = "name", lower: bool = False) -> str:
    """Return ``name`` if it is a usable C identifier, else raise :class:`BvqError`.

    >>> c_ident("bvq_robot")
    'bvq_robot'
    >>> c_ident("2fast")
    Traceback (most recent call last):
    ...
    bvq.errors.BvqError: name '2fast' is not a C identifier (letters, digits, _; not starting with a digit)
    >>> c_ident("int")
    Traceback (most recent call last):
    ...
    bvq.errors.BvqError: name 'int' is a C keyword
    """
    if not isinstance(name, str) or not _IDENT.match(name):
        raise BvqError(f"{what} {name!r} is not a C identifier (letters, digits, _; not starting with a digit)")
    if name in C_KEYWORDS:
        raise BvqError(f"{what} {name!r} is a C keyword")
    if name.startswith("__") or re.match(r"_[A-Z]", name):
        raise BvqError(f"{what} {name!r} is reserved for the C implementation")
    if len(name) > 63:  # C99's guaranteed significant length; also a file and folder name
        raise BvqError(f"{what} {name[:20]!r}...: longer than 63 characters")
    if lower and name != name.lower():
        raise BvqError(f"{what} {name!r} must be lower case (its upper-case form names macros)")
    return name


def c_int(value: int, ctype: str = "int16_t") -> str:
    """A C integer literal that fits ``ctype`` (range-checked, so a table can never wrap).

    >>> c_int(-127, "int8_t"), c_int(800, "uint16_t"), c_int(70000, "int32_t")
    ('-127', '800', '70000L')
    >>> c_int(300, "int8_t")
    Traceback (most recent call last):
    ...
    bvq.errors.BvqError: value 300 does not fit int8_t
    """
    lo, hi = _RANGES[ctype]
    if not isinstance(value, int) or not lo <= value <= hi:
        raise BvqError(f"value {value!r} does not fit {ctype}")
    # int is 16 bit on AVR: wider literals get an L so they mean the same on every target
    suffix = "L" if not -32768 <= value <= 32767 else ""
    return f"{value}{suffix}"


_RANGES = {
    "int8_t": (-128, 127),
    "uint8_t": (0, 255),
    "int16_t": (-32768, 32767),
    "uint16_t": (0, 65535),
    "int32_t": (-(2**31), 2**31 - 1),
}


def c_rows(values: Sequence[int], ctype: str, per_line: int = 8, indent: str = "  ") -> str:
    """Comma-separated literals wrapped to short lines (phone-width), no trailing comma.

    >>> print(c_rows([800, 800, 640, 512], "uint16_t", per_line=2))
      800, 800,
      640, 512
    """
    lits = [c_int(v, ctype) for v in values]
    lines = [", ".join(lits[i : i + per_line]) for i in range(0, len(lits), per_line)]
    return ",\n".join(indent + line for line in lines)


def c_table(ctype: str, name: str, values: Sequence[int], per_line: int = 8, storage: str = "BVQ_FLASH") -> str:
    """A ``static const`` 1-D table placed by the storage macro.

    >>> print(c_table("uint16_t", "bvq_lut", [800, 700, 600], per_line=2))
    static const uint16_t bvq_lut[3] BVQ_FLASH = {
      800, 700,
      600
    };
    """
    c_ident(name, "table name")
    return f"static const {ctype} {name}[{len(values)}] {storage} = {{\n{c_rows(values, ctype, per_line)}\n}};"


def c_table2(ctype: str, name: str, rows: Sequence[Sequence[int]], storage: str = "BVQ_FLASH", labels: Iterable[str] | None = None) -> str:
    """A ``static const`` 2-D table, one row per line, each with an optional ``/* label */``.

    >>> print(c_table2("int8_t", "bvq_q", [[1, -2], [0, 127]], labels=["s0", "s1"]))
    static const int8_t bvq_q[2][2] BVQ_FLASH = {
      {  1,  -2}, /* s0 */
      {  0, 127} /* s1 */
    };
    """
    c_ident(name, "table name")
    rows = [list(r) for r in rows]
    if not rows or len({len(r) for r in rows}) != 1:
        raise BvqError(f"table {name}: rows must be non-empty and equal length")
    labels = list(labels) if labels is not None else [None] * len(rows)
    width = max(len(c_int(v, ctype)) for r in rows for v in r)
    out = []
    for i, (r, lab) in enumerate(zip(rows, labels)):
        cells = ", ".join(c_int(v, ctype).rjust(width) for v in r)
        comma = "," if i + 1 < len(rows) else ""
        note = f" /* {lab} */" if lab else ""
        out.append(f"  {{{cells}}}{comma}{note}")
    body = "\n".join(out)
    return f"static const {ctype} {name}[{len(rows)}][{len(rows[0])}] {storage} = {{\n{body}\n}};"


def c_define(name: str, value: int | str, comment: str = "") -> str:
    """One ``#define``, with the value parenthesised when negative and an optional comment.

    >>> c_define("BVQ_PWM_MAX", 255, "analogWrite full scale")
    '#define BVQ_PWM_MAX 255 /* analogWrite full scale */'
    >>> c_define("BVQ_DR_GAIN_Q8", -3)
    '#define BVQ_DR_GAIN_Q8 (-3)'
    """
    c_ident(name, "macro name")
    v = f"({value})" if isinstance(value, int) and value < 0 else str(value)
    return f"#define {name} {v}" + (f" /* {comment} */" if comment else "")


#: Generated C is read on phones too: lines aim at 72 columns.
WIDTH = 72


def _break_cost(before: str, after: str) -> int:
    """How much a line break between two words hurts reading."""
    if before.endswith("."):
        return 0
    if before[-1] in ";:":
        return 4
    if before[-1] in ",)" or after.startswith("("):
        return 8
    return 20


def wrap_text(text: str, room: int, last_room: int | None = None) -> list[str]:
    """``text`` in as few lines of ``room`` columns as it takes (the last
    one ``last_room``), broken where it reads best: after a sentence or a
    clause rather than mid-phrase, and into lines of even length, so a
    doc does not end in one orphaned word.

    >>> wrap_text("left motor duty, signed counts (Mega 0..255, STM32 0..1000)", 40)
    ['left motor duty, signed counts', '(Mega 0..255, STM32 0..1000)']
    """
    words = text.split()
    last_room = room if last_room is None else last_room
    if any(len(w) > last_room for w in words):  # no way to fit: wrap, overlong
        return textwrap.wrap(text, room, break_long_words=False)

    def lines_at(cuts: tuple[int, ...]) -> list[str]:
        b = (0, *cuts, len(words))
        return [" ".join(words[i:j]) for i, j in zip(b, b[1:])]

    def fits(lines: list[str]) -> bool:
        return all(len(ln) <= room for ln in lines) and len(lines[-1]) <= last_room

    def cost(lines: list[str]) -> float:
        lens = [len(ln) for ln in lines]
        breaks = sum(_break_cost(a, b.split()[0]) for a, b in zip(lines, lines[1:]))
        return (max(lens) - min(lens)) / 4 + breaks

    for n in range(1, len(words) + 1):
        if n > 4:  # docs are a sentence or two; past that, plain greedy
            return textwrap.wrap(text, min(room, last_room), break_long_words=False)
        found = [ln for ln in map(lines_at, combinations(range(1, len(words)), n - 1))
                 if fits(ln)]
        if found:
            return min(found, key=cost)
    raise AssertionError("unreachable")


def c_comment(text: str, indent: str = "", width: int = WIDTH) -> str:
    """``/* text */``, on one line if it fits in ``width`` columns, else
    wrapped by :func:`wrap_text`.

    >>> print(c_comment("a */ b"))
    /* a * / b */
    >>> print(c_comment("one two three, four five", "  ", 24))
      /* one two three,
       * four five */
    """
    text = text.replace("*/", "* /")  # a "*/" in the text must not end the comment early
    one = f"{indent}/* {text} */"
    if len(one) <= width:
        return one
    room = width - len(indent) - 3  # after "/* " or " * "
    lines = wrap_text(text, room, room - 3)  # the last one ends in " */"
    rest = [f"{indent} * {ln}" for ln in lines[1:]]
    return "\n".join([f"{indent}/* {lines[0]}", *rest]) + " */"
