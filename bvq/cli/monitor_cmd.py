"""``bvq monitor``: watch a robot's telemetry live, log it to CSV, or plot a recorded log."""

from __future__ import annotations

import sys
import time

import click

from bvq.errors import BvqError
from bvq.pipeline.actions import ACTION_SETS


@click.command("monitor")
@click.option("--port", "-p", help="serial port, e.g. /dev/ttyACM0 (Mega), /dev/ttyUSB0 (USB-serial on STM32 USART1)")
@click.option("--baud", "-b", type=int, default=115200, show_default=True)
@click.option("--csv", "csv_path", type=click.Path(dir_okay=False), help="log every telemetry frame to this CSV")
@click.option("--duration", "-d", type=float, help="stop after this many seconds (default: until Ctrl-C)")
@click.option("--frames", "max_frames", type=int, help="stop after this many telemetry frames")
@click.option("--actions", "action_set", type=click.Choice(sorted(ACTION_SETS)), default="paper", show_default=True,
              help="action set, for naming actions")
@click.option("--live/--no-live", default=None, help="rich live view (default: when stdout is a terminal)")
@click.option("--screenshot", type=click.Path(dir_okay=False), help="save the final screen as .svg, .txt or .html")
@click.option("--replay", type=click.Path(exists=True, dir_okay=False), help="plot a CSV log instead of reading a port")
@click.option("--output", "-o", type=click.Path(dir_okay=False), help="PNG for --replay")
def command(port, baud, csv_path, duration, max_frames, action_set, live, screenshot, replay, output):
    """Show what a running robot decides: state, action, rates, histograms, link errors."""
    names = [a.name for a in ACTION_SETS[action_set].actions]
    if replay:
        if port:
            raise BvqError("--replay reads a log; do not also give --port")
        from bvq.telemetry.replay import plot_timeline

        out = output or str(replay).rsplit(".", 1)[0] + ".png"
        n = plot_timeline(replay, out, names)
        click.echo(f"monitor: plotted {n} frames from {replay} to {out}")
        return
    if not port:
        raise BvqError("give --port (or --replay LOG.csv)")
    if duration is not None and duration <= 0:
        raise BvqError("--duration must be positive")
    if max_frames is not None and max_frames <= 0:
        raise BvqError("--frames must be positive")
    run_monitor(port, baud, csv_path, duration, max_frames, names,
                sys.stdout.isatty() if live is None else live, screenshot)


def run_monitor(port, baud, csv_path, duration, max_frames, names, live, screenshot) -> None:
    from rich.console import Console
    from rich.live import Live

    from bvq.telemetry.codec import StreamDecoder
    from bvq.telemetry.csvlog import CsvLog
    from bvq.telemetry.link import Link
    from bvq.telemetry.view import MonitorState, render, summary_line

    ms = MonitorState(names)
    events_out = (lambda m: None) if live else (lambda m: click.echo(f"monitor: {m}", err=True))

    def event(msg: str) -> None:
        ms.event(msg)
        events_out(msg)

    link = Link(port, baud, on_event=event)  # raises a one-line BvqError if the port cannot open
    log = CsvLog(csv_path) if csv_path else None
    dec = StreamDecoder()
    console = Console(record=bool(screenshot))
    view = lambda: render(ms, dec.stats, port, baud, duration)  # noqa: E731
    live_ctx = Live(view(), console=console, refresh_per_second=4, transient=False) if live else None
    last_draw = 0.0
    was_connected = True
    try:
        if live_ctx:
            live_ctx.start()
        while True:
            data = link.read()
            if link.connected != was_connected:
                was_connected = link.connected
                ms.status = "connected" if was_connected else "reconnecting"
                if was_connected:
                    dec.reset_sequence()  # the robot may have restarted while away
            now = time.monotonic()
            for pkt in dec.feed(data):
                ms.add(pkt)
                if log and pkt.name == "telemetry":
                    log.write(now - ms.t0, pkt.values)
            if max_frames and ms.telemetry >= max_frames:
                break
            if duration and now - ms.t0 >= duration:
                break
            if live_ctx and now - last_draw >= 0.25:
                live_ctx.update(view())
                last_draw = now
    except KeyboardInterrupt:
        pass
    finally:
        if live_ctx:
            live_ctx.update(view())
            live_ctx.stop()
        link.close()
        if log:
            log.close()
    if screenshot:
        _save_screen(screenshot, view(), console if live else None)
    click.echo(summary_line(ms, dec.stats, link.reconnects))
    if log:
        click.echo(f"monitor: {log.rows} frames logged to {csv_path}")


def _save_screen(path: str, renderable, console) -> None:
    from rich.console import Console

    from bvq import atomic

    rec = Console(record=True, width=110, file=open("/dev/null", "w"), force_terminal=True, color_system="truecolor")
    rec.print(renderable)
    if path.endswith(".svg"):
        atomic.write_text(path, rec.export_svg(title="bvq monitor"))
    elif path.endswith(".html"):
        atomic.write_text(path, rec.export_html())
    else:
        atomic.write_text(path, rec.export_text())
