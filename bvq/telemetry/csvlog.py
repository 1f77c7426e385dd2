"""CSV logs of telemetry frames: one row per frame, the field names of fields.TELEMETRY.

A live log cannot be written in one atomic step, so rows go to ``.<name>.part`` beside the
target and the file is renamed to its real name when the monitor exits (also on Ctrl-C). A
crash leaves the ``.part`` file: every complete line in it is a valid row.
"""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path

from bvq.errors import BvqError
from bvq.telemetry.fields import TELEMETRY

COLUMNS = ["host_s", *(f.name for f in TELEMETRY.fields)]


class CsvLog:
    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self.part = self.path.with_name(f".{self.path.name}.part")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._fh = open(self.part, "w", newline="", encoding="utf-8")
        except OSError as e:
            raise BvqError(f"cannot write CSV log {self.path}: {e.strerror}") from None
        self._w = csv.writer(self._fh, lineterminator="\n")
        self._w.writerow(COLUMNS)
        self.rows = 0

    def write(self, host_s: float, values: dict[str, int]) -> None:
        self._w.writerow([f"{host_s:.4f}", *(values[f.name] for f in TELEMETRY.fields)])
        self.rows += 1
        if self.rows % 50 == 0:
            self._fh.flush()

    def close(self) -> None:
        if self._fh.closed:
            return
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self._fh.close()
        os.replace(self.part, self.path)


def read_log(path: str | os.PathLike) -> dict[str, list[float]]:
    """Columns of a log written by :class:`CsvLog`; a :class:`BvqError` if it is not one."""
    path = Path(path)
    if path.exists() and not path.is_file():
        raise BvqError(f"{path}: not a telemetry log (a folder or a device)")
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except OSError as e:
        raise BvqError(f"cannot read telemetry log {path}: {e.strerror}") from None
    except (UnicodeDecodeError, csv.Error):
        raise BvqError(f"{path}: not a bvq telemetry log (not CSV text)") from None
    if not rows or rows[0] != COLUMNS:
        raise BvqError(f"{path}: not a bvq telemetry log (header should be {','.join(COLUMNS)})")
    cols: dict[str, list[float]] = {c: [] for c in COLUMNS}
    for n, row in enumerate(rows[1:], start=2):
        if len(row) != len(COLUMNS):
            if n == len(rows):
                break  # a last line cut by a crash
            raise BvqError(f"{path}: line {n} has {len(row)} columns, expected {len(COLUMNS)}")
        try:
            vals = [float(v) for v in row]
        except ValueError:
            raise BvqError(f"{path}: line {n} has a non-number") from None
        if not all(math.isfinite(v) for v in vals):
            raise BvqError(f"{path}: line {n} has a NaN or infinite value")
        for c, v in zip(COLUMNS, vals):
            cols[c].append(v)
    return cols
