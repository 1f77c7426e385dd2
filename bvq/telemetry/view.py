"""What the monitor shows: a running summary of the frames (:class:`MonitorState`) and its
rich rendering (:func:`render`). No I/O here, so a test or a screenshot can drive it."""

from __future__ import annotations

import time
from collections import Counter, deque

from rich.console import Group
from rich.panel import Panel
from rich.table import Table
from rich.text import Text

from bvq.telemetry.codec import Packet, Stats
from bvq.telemetry.fields import FLAG_NAMES


class MonitorState:
    def __init__(self, action_names: list[str], clock=time.monotonic, known: dict[int, list[str]] | None = None):
        """``known``: action names by policy id (the first 32 bits of its sha256, as the board's
        ``hello`` announces it); with it, a board that announces another policy is shown with
        numbered actions instead of names that would be wrong. Without it the names are fixed."""
        self.action_names = action_names
        self.known = known
        self.board_policy: int | None = None
        self.clock = clock
        self.t0 = clock()
        self.last: dict[str, int] | None = None
        self.actions: Counter[int] = Counter()
        self.states: Counter[int] = Counter()
        self.telemetry = 0
        self._arrivals: deque[float] = deque(maxlen=256)
        self.events: deque[str] = deque(maxlen=3)
        self.status = "connected"

    def add(self, pkt: Packet) -> None:
        if pkt.name == "hello":
            self._hello(pkt.values)
        if pkt.name != "telemetry":
            return
        v = pkt.values
        self.last = v
        self.telemetry += 1
        self.actions[v["action"]] += 1
        self.states[v["state"]] += 1
        self._arrivals.append(self.clock())

    def _hello(self, v: dict[str, int]) -> None:
        pid = v["policy"]
        if self.known is None or pid == self.board_policy:
            return
        self.board_policy = pid
        names = self.known.get(pid)
        if names is None or len(names) != v["n_actions"]:
            names = [f"#{a}" for a in range(v["n_actions"])]
            self.event(f"the board runs policy {pid:08x}, not the one given: actions by number")
        self.action_names = names

    def event(self, msg: str) -> None:
        self.events.append(f"{self.clock() - self.t0:7.1f}s  {msg}")

    def rate(self, window_s: float = 2.0) -> float:
        """Frames per second over the last ``window_s`` seconds of arrivals."""
        now = self.clock()
        recent = [t for t in self._arrivals if now - t <= window_s]
        if len(recent) < 2:
            return 0.0
        span = max(now - recent[0], recent[-1] - recent[0])
        return (len(recent) - 1) / span if span > 0 else 0.0

    def action_name(self, a: int) -> str:
        return self.action_names[a] if 0 <= a < len(self.action_names) else f"#{a}"


def _bars(counter: Counter[int], label, width: int = 28, top: int | None = None) -> Table:
    t = Table.grid(padding=(0, 1))
    t.add_column(justify="right", no_wrap=True)
    t.add_column(no_wrap=True)
    t.add_column(justify="right")
    total = sum(counter.values()) or 1
    items = counter.most_common(top) if top else sorted(counter.items())
    peak = max((c for _, c in items), default=1)
    for k, c in items:
        n = round(width * c / peak)
        t.add_row(label(k), Text("█" * n, style="cyan"), f"{100 * c / total:5.1f}%")
    if not items:
        t.add_row("-", "", "")
    return t


def flag_text(flags: int) -> str:
    names = [n for bit, n in FLAG_NAMES.items() if flags & bit]
    return ",".join(names) if names else "-"


def render(ms: MonitorState, stats: Stats, port: str, baud: int, duration: float | None) -> Panel:
    elapsed = ms.clock() - ms.t0
    head = Table.grid(padding=(0, 2))
    for _ in range(4):
        head.add_column()
    dur = f" / {duration:.0f} s" if duration else ""
    status_style = "green" if ms.status == "connected" else "bold yellow"
    head.add_row(
        f"[bold]{port}[/] @ {baud}",
        Text(ms.status, style=status_style),
        f"elapsed {elapsed:6.1f} s{dur}",
        f"[bold]{ms.rate():5.1f}[/] frames/s",
    )
    errs = Table.grid(padding=(0, 2))
    for _ in range(7):
        errs.add_column()
    crc_style = "bold red" if stats.crc_errors else "green"
    errs.add_row(
        f"frames [bold]{stats.frames}[/]",
        Text(f"CRC errors {stats.crc_errors}", style=crc_style),
        Text(f"dropped {stats.dropped}{_skips(stats)}", style="bold yellow" if stats.dropped else ""),
        f"malformed {stats.malformed}",
        f"dup {stats.duplicates}",
        Text(f"other protocol {stats.bad_version + stats.unknown_type}",
             style="bold red" if stats.bad_version + stats.unknown_type else ""),
        f"bytes {stats.bytes}",
    )
    last = Table(box=None, show_header=True, header_style="bold", pad_edge=False)
    cols = ["seq", "t ms", "ADC L/R", "mm L/R", "bearing°", "state", "action", "PWM L/R", "cycles", "flags"]
    for c in cols:
        last.add_column(c, justify="right" if c not in ("action", "flags") else "left", no_wrap=True)
    v = ms.last
    if v is None:
        last.add_row(*(["-"] * len(cols)))
    else:
        last.add_row(
            str(v["seq"]), str(v["time_ms"]), f"{v['adc_l']}/{v['adc_r']}", f"{v['mm_l']}/{v['mm_r']}",
            f"{v['bearing'] * 360 / 65536:5.1f}", f"[bold]{v['state']}[/]", f"[bold]{ms.action_name(v['action'])}[/]",
            f"{v['pwm_l']}/{v['pwm_r']}", str(v["decide_cycles"]), flag_text(v["flags"]),
        )
    hist = Table.grid(padding=(0, 4))
    hist.add_column()
    hist.add_column()
    hist.add_row("[bold]actions[/]", "[bold]states (top 10)[/]")
    hist.add_row(_bars(ms.actions, ms.action_name), _bars(ms.states, lambda s: f"s{s}", top=10))
    parts = [head, errs, Text(""), last, Text(""), hist]
    if ms.events:
        parts += [Text(""), Text("\n".join(ms.events), style="dim")]
    return Panel(Group(*parts), title="bvq monitor", border_style="blue")


def summary_line(ms: MonitorState, stats: Stats, link_reconnects: int) -> str:
    elapsed = ms.clock() - ms.t0
    avg = ms.telemetry / elapsed if elapsed > 0 else 0.0
    return (
        f"monitor: {stats.frames} frames ({ms.telemetry} telemetry) in {elapsed:.1f} s ({avg:.1f}/s), "
        f"{stats.crc_errors} CRC errors, {stats.dropped} dropped{_skips(stats)}, {stats.malformed} malformed, "
        f"{stats.duplicates} duplicates, {stats.bad_version} of another protocol version, "
        f"{stats.unknown_type} of an unknown type, {link_reconnects} reconnects"
    )


def _skips(stats: Stats) -> str:
    """Why frames were dropped, when the robot says it skipped some (its TX buffer was full)."""
    return f" ({stats.robot_skips} flagged tx_overflow: skipped on the robot, its TX buffer full)" if stats.robot_skips else ""
