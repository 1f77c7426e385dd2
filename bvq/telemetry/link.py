"""A serial port that comes back: open with a one-line error, read, reconnect when it goes away.

USB-serial adapters vanish when a robot is unplugged or reset (the Mega's ATmega16U2 re-enumerates
on every DTR reset); the monitor keeps the same path and waits for it to return.
"""

from __future__ import annotations

import os
import time
from typing import Callable

import serial

from bvq.errors import BvqError


#: after opening, bytes that keep arriving without a pause this long are a backlog, not live frames
STALE_QUIET_S = 0.01
#: ... but the discarding stops after this long whatever comes (a 50 Hz board is never quiet long)
STALE_MAX_S = 0.1


def open_port(port: str, baud: int, timeout: float = 0.05) -> serial.Serial:
    """Open ``port`` or raise a :class:`BvqError` saying why in one line.

    A board that ran before the port was opened has a backlog waiting: an old stretch of
    frames (as much as a buffer holds) followed by a gap where its writes were refused.
    pyserial flushes what the OS holds, but a USB-serial bridge or an emulator delivers its
    own buffer right after the open; counting sequence numbers from it would report the gap as
    frames dropped on a clean link. So what arrives in that first burst is discarded."""
    try:
        ser = serial.Serial(port, baudrate=baud, timeout=timeout)
        _discard_backlog(ser)
        return ser
    except (serial.SerialException, OSError, ValueError) as e:
        errno_ = getattr(e, "errno", None)
        reason = os.strerror(errno_) if isinstance(errno_, int) else (str(e).splitlines() or [type(e).__name__])[0]
        raise BvqError(f"cannot open serial port {port} at {baud} baud: {reason}") from None


def _discard_backlog(ser: serial.Serial) -> None:
    """Read and drop bytes until the line is quiet for :data:`STALE_QUIET_S` (or
    :data:`STALE_MAX_S` have passed)."""
    end = time.monotonic() + STALE_MAX_S
    quiet_since = time.monotonic()
    while time.monotonic() < end:
        n = ser.in_waiting
        if n:
            ser.read(n)
            quiet_since = time.monotonic()
        elif time.monotonic() - quiet_since >= STALE_QUIET_S:
            return
        else:
            time.sleep(0.001)


class Link:
    """Reads bytes from a port and reopens it after it disappears.

    ``read()`` returns b"" while disconnected; ``connected`` and ``reconnects`` tell the view.
    """

    def __init__(self, port: str, baud: int, retry_s: float = 0.25, on_event: Callable[[str], None] | None = None):
        self.port, self.baud, self.retry_s = port, baud, retry_s
        self.on_event = on_event or (lambda msg: None)
        self.ser: serial.Serial | None = open_port(port, baud)
        self.reconnects = 0
        self._next_try = 0.0

    @property
    def connected(self) -> bool:
        return self.ser is not None

    def read(self) -> bytes:
        if self.ser is None:
            now = time.monotonic()
            if now < self._next_try:
                time.sleep(min(0.05, self._next_try - now))
                return b""
            try:
                self.ser = open_port(self.port, self.baud)
            except BvqError:
                self._next_try = now + self.retry_s
                return b""
            self.reconnects += 1
            self.on_event(f"reconnected to {self.port}")
        try:
            n = self.ser.in_waiting
            return self.ser.read(n if n else 1)
        except (serial.SerialException, OSError) as e:
            self.on_event(f"port lost ({str(e).splitlines()[0] if str(e) else e.__class__.__name__}); reconnecting")
            self._drop()
            return b""

    def write(self, data: bytes) -> None:
        if self.ser is None:
            raise BvqError(f"serial port {self.port} is not connected")
        try:
            self.ser.write(data)
        except (serial.SerialException, OSError) as e:
            self._drop()
            raise BvqError(f"writing to {self.port} failed: {e}") from None

    def _drop(self) -> None:
        try:
            if self.ser is not None:
                self.ser.close()
        except (serial.SerialException, OSError):
            pass
        self.ser = None
        self._next_try = time.monotonic() + self.retry_s

    def close(self) -> None:
        self._drop()
