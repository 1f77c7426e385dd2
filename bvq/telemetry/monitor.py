"""``bvq monitor``'s loop: read a link, decode, log to CSV, draw the live view, save a screenshot.

A library function (the CLI and ``python -m bvq.hil.demo`` both run it); every line it prints
goes through ``echo(line, err=False)``.
"""

from __future__ import annotations

import signal
import threading
import time
from pathlib import Path
from typing import Callable

from rich.console import Console
from rich.live import Live

from bvq import atomic
from bvq.telemetry.codec import StreamDecoder
from bvq.telemetry.csvlog import CsvLog
from bvq.telemetry.link import Link
from bvq.telemetry.view import MonitorState, render, summary_line


def _stop(_signum, _frame) -> None:
    raise KeyboardInterrupt


def watch(port, baud, csv_path, duration, max_frames, names, live, screenshot,
          echo: Callable[..., None], known: dict[int, list[str]] | None = None) -> None:
    """``names`` label the actions until the board's ``hello`` says which policy it runs;
    ``known`` (see :class:`~bvq.telemetry.view.MonitorState`) then picks the names."""
    ms = MonitorState(names, known=known)
    events_out = (lambda m: None) if live else (lambda m: echo(f"monitor: {m}", err=True))

    def event(msg: str) -> None:
        ms.event(msg)
        events_out(msg)

    link = Link(port, baud, on_event=event)  # raises a one-line BvqError if the port cannot open
    log = CsvLog(csv_path) if csv_path else None
    dec = StreamDecoder()
    console = Console(record=bool(screenshot))
    view = lambda: render(ms, dec.stats, port, baud, duration)  # noqa: E731
    live_ctx = Live(view(), console=console, refresh_per_second=4, transient=False) if live else None
    last_draw = [0.0]

    def redraw(now: float) -> None:
        if live_ctx and now - last_draw[0] >= 0.25:
            live_ctx.update(view())
            last_draw[0] = now

    main = threading.current_thread() is threading.main_thread()
    term = signal.signal(signal.SIGTERM, _stop) if main else None  # kill, timeout: stop as Ctrl-C does
    try:
        if live_ctx:
            live_ctx.start()
        _read(link, dec, ms, log, max_frames, duration, redraw)
    except KeyboardInterrupt:
        pass
    finally:
        if main:
            signal.signal(signal.SIGTERM, term)
        if live_ctx:
            live_ctx.update(view())
            live_ctx.stop()
        link.close()
        if log:
            log.close()
    if screenshot:
        _save_screen(screenshot, view())
    echo(summary_line(ms, dec.stats, link.reconnects))
    if log:
        echo(f"monitor: {log.rows} frames logged to {csv_path}")


def _read(link, dec, ms, log, max_frames, duration, redraw: Callable[[float], None]) -> None:
    """Read, decode and log until ``max_frames`` telemetry frames or ``duration`` seconds; a
    reconnect resets the sequence count (the robot may have restarted while away)."""
    was_connected = True
    while True:
        data = link.read()
        if link.connected != was_connected:
            was_connected = link.connected
            ms.status = "connected" if was_connected else "reconnecting"
            if was_connected:
                dec.reset_sequence()
        now = time.monotonic()
        for pkt in dec.feed(data):
            ms.add(pkt)
            if log and pkt.name == "telemetry":
                log.write(now - ms.t0, pkt.values)
        if max_frames and ms.telemetry >= max_frames:
            return
        if duration and now - ms.t0 >= duration:
            return
        redraw(now)


#: what ``--screenshot`` can write, by file name
SCREEN_FORMATS = (".svg", ".html", ".txt")


def _save_screen(path: str, renderable) -> None:
    rec = Console(record=True, width=110, file=open("/dev/null", "w"), force_terminal=True, color_system="truecolor")
    rec.print(renderable)
    kind = Path(path).suffix.lower()
    if kind == ".svg":
        atomic.write_text(path, rec.export_svg(title="bvq monitor"))
    elif kind == ".html":
        atomic.write_text(path, rec.export_html())
    else:
        atomic.write_text(path, rec.export_text())
