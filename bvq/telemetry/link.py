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


def open_port(port: str, baud: int, timeout: float = 0.05) -> serial.Serial:
    """Open ``port`` or raise a :class:`BvqError` saying why in one line."""
    try:
        return serial.Serial(port, baudrate=baud, timeout=timeout)
    except (serial.SerialException, OSError, ValueError) as e:
        errno_ = getattr(e, "errno", None)
        reason = os.strerror(errno_) if isinstance(errno_, int) else (str(e).splitlines() or [type(e).__name__])[0]
        raise BvqError(f"cannot open serial port {port} at {baud} baud: {reason}") from None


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
