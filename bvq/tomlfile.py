"""Reading a TOML settings file, with the one-line errors every command gives for a bad one."""

from __future__ import annotations

import tomllib
from pathlib import Path

from bvq.errors import BvqError


def read(path: str | Path, what: str) -> dict:
    """The parsed file; ``what`` ("config", "experiment config") starts each error line."""
    if Path(path).exists() and not Path(path).is_file():
        raise BvqError(f"{what}: {path} is not a file (a folder or a device)")
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except OSError as e:
        raise BvqError(f"{what}: cannot read {path}: {e.strerror}") from None
    except UnicodeDecodeError as e:  # TOML is UTF-8; tomllib lets the codec's error through
        raise BvqError(f"{what}: {path} is not UTF-8 text (byte {e.start}): not a TOML file") from None
    except tomllib.TOMLDecodeError as e:
        raise BvqError(f"{what}: {path} is not valid TOML: {e}") from None
