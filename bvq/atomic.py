"""Atomic file writes: a crash or a bad input never leaves a half-written output behind.

Commands check their outputs with :func:`check_outputs` before any work (so a long run does not
fail at its end), render everything in memory, and write with :func:`write_all`.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from bvq.errors import BvqError

PathLike = str | os.PathLike


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _existing_ancestor(path: Path) -> Path:
    a = path.absolute().parent
    while not a.exists():
        a = a.parent
    return a


def check_outputs(outputs: dict[str, PathLike | None], inputs: dict[str, PathLike | None] | None = None) -> None:
    """Refuse, before any work, an output that cannot be written: its folder is missing, is not
    writable or is a file; the output is a folder; or it is an input or another output.

    Keys are the option names the user typed (``"-o"``, ``"--log"``); ``None`` values are skipped.
    """
    taken = {Path(p).resolve(): k for k, p in (inputs or {}).items() if p}
    for opt, p in outputs.items():
        if p is None:
            continue
        if not str(p):
            raise BvqError(f"{opt} is empty: give a file name, or leave the option out")
        path = Path(p)
        if path.is_dir():
            raise BvqError(f"{opt} {p}: is a folder")
        if not path.parent.is_dir():
            a = _existing_ancestor(path)
            raise BvqError(f"{opt} {p}: " + ("its folder does not exist" if a.is_dir() else f"{a} is a file, not a folder"))
        if not os.access(path.parent, os.W_OK | os.X_OK):
            raise BvqError(f"{opt} {p}: cannot write in {path.parent}")
        r = path.resolve()
        if r in taken:
            raise BvqError(f"{opt} {p}: is also {taken[r]}; give it another name")
        taken[r] = opt


def check_suffix(opt: str, p: PathLike | None, suffix: str) -> None:
    """A PNG (or other fixed-format) output must be named for what it holds."""
    if p and Path(p).suffix.lower() != suffix:
        raise BvqError(f"{opt} {p}: writes {suffix[1:].upper()}; name it *{suffix}")


def check_folder_output(opt: str, p: PathLike, inputs: dict[str, PathLike | None] | None = None,
                        empty: bool = False) -> None:
    """An output folder (created with its parents, replaced whole) must be named, must not be a
    file, a symlink or under a file, must not hold an input, and its nearest existing ancestor
    must be writable; with ``empty``, an existing one must be empty."""
    path = Path(p)
    if not str(p) or path.name in ("", ".", ".."):
        raise BvqError(f"{opt} {p!r}: name the folder (not '', . or ..)")
    if path.is_symlink():
        raise BvqError(f"{opt} {p}: is a symlink; give the folder itself")
    if path.exists() and not path.is_dir():
        raise BvqError(f"{opt} {p}: exists and is not a folder")
    for k, q in (inputs or {}).items():
        if q and path.resolve() in Path(q).resolve().parents:
            raise BvqError(f"{opt} {p}: holds {k} {q}, which writing the folder would delete")
    if empty and path.is_dir() and any(path.iterdir()):
        raise BvqError(f"{opt} {p}: is not empty; give a new or empty folder")
    a = path if path.exists() else _existing_ancestor(path)
    if not a.is_dir():
        raise BvqError(f"{opt} {p}: {a} is a file, not a folder")
    if not os.access(a, os.W_OK | os.X_OK):
        raise BvqError(f"{opt} {p}: cannot write in {a}")


def _stage(path: Path, data: bytes) -> str:
    """``data`` in a synced temporary file beside ``path``, with the usual ``0666 & ~umask``
    mode (not ``mkstemp``'s private 0600); returns its name."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return tmp


def write_all(files: dict[PathLike, bytes | str]) -> None:
    """Write several files all or none: every one is staged and synced first, then all are
    renamed into place. Text is UTF-8 with ``\\n`` line ends on every platform."""
    staged: list[tuple[str, Path]] = []
    try:
        for p, data in files.items():
            path = Path(p)
            try:
                staged.append((_stage(path, data.encode("utf-8") if isinstance(data, str) else data), path))
            except OSError as e:
                raise BvqError(f"{path}: cannot write ({e.strerror})") from None
        for tmp, path in staged:
            try:
                os.replace(tmp, path)
            except OSError as e:
                raise BvqError(f"{path}: cannot write ({e.strerror})") from None
    finally:
        for tmp, _ in staged:
            Path(tmp).unlink(missing_ok=True)


def write_bytes(path: PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file in the same folder and an atomic rename."""
    write_all({path: data})


def write_text(path: PathLike, text: str) -> None:
    """Text version of :func:`write_bytes`."""
    write_all({path: text})
