"""Draws a :class:`~bvq.viz.scene.Recording` as RGB frames with matplotlib (Agg).

The map, the walls and the goal are drawn once; each frame restores that background and draws
only what moves (blitting), so a few hundred frames take seconds. Frames are 480 x 320 px,
and the same recording always gives the same pixels (no clocks, no fonts chosen at random).
"""

from __future__ import annotations

import math
import textwrap
from typing import Iterator

import numpy as np

from bvq.experiments.figures import draw_world
from bvq.sim.world import BAM_PER_RAD
from bvq.telemetry.fields import FLAG_CONTACT, FLAG_NAMES
from bvq.viz.scene import Frame, Recording, Scene

WIDTH_PX, HEIGHT_PX, DPI = 480, 320, 80  #: even sizes: H.264's 4:2:0 needs them
BEARING_LINE_M = 0.3  #: length of the dashed goal-direction line from the robot's centre
_LOCAL_HEADING = math.pi / 2  #: a robot without a pose is drawn at the origin, facing up


def pick(n: int, every: int) -> list[int]:
    """Every ``every``-th of ``n`` frames, always ending on the last one."""
    idx = list(range(0, n, every))
    if idx[-1] != n - 1:
        idx.append(n - 1)
    return idx


def _figure(scene: Scene):
    import matplotlib  # deferred, here and below: matplotlib loads only when a frame is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(WIDTH_PX / DPI, HEIGHT_PX / DPI), dpi=DPI)
    ax = fig.add_axes((0.0, 0.0, HEIGHT_PX / WIDTH_PX, 1.0))
    panel = fig.add_axes((0.68, 0.3, 0.31, 0.68))
    bars = fig.add_axes((0.73, 0.06, 0.24, 0.14))
    panel.text(0.0, 1.0, "\n".join(textwrap.wrap(scene.title, 30)), fontsize=7, va="top", transform=panel.transAxes)
    panel.set_axis_off()
    bars.set_xlim(-1.0, 1.0)
    bars.set_ylim(-0.6, 1.6)
    bars.set_yticks([0, 1], ["R", "L"], fontsize=7)
    bars.set_xticks([-1, 0, 1], ["-1", "0", "1"], fontsize=6)
    bars.axvline(0.0, color="0.5", lw=0.6)
    bars.set_title("wheel duty", fontsize=7, pad=2)
    if scene.size is not None:
        draw_world(ax, {"size": scene.size, "rects": scene.rects, "goal": scene.goal, "goal_radius": scene.goal_radius_m})
    else:
        ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    return plt, fig, ax, panel, bars


class _Artists:
    """Everything that changes from frame to frame, created once and updated in place."""

    def __init__(self, scene: Scene, ax, panel, bars, n_movers: int):
        import matplotlib  # deferred, as in _figure
        import matplotlib.patches as mp
        from matplotlib.collections import LineCollection

        self.scene = scene
        self.cmap = matplotlib.colormaps["RdYlGn"]
        self.trail = ax.plot([], [], color="tab:blue", lw=1.0, alpha=0.7)[0]
        self.movers = [ax.add_patch(mp.Circle((0, 0), 0.1, color="tab:purple", alpha=0.6)) for _ in range(n_movers)]
        self.beams = ax.add_collection(LineCollection([], linewidths=2.0))
        self.body = ax.add_patch(mp.Circle((0, 0), scene.body_radius_m, facecolor="lightsteelblue", lw=1.2))
        self.nose = ax.plot([], [], color="navy", lw=1.5)[0]
        self.to_goal = ax.plot([], [], color="goldenrod", lw=1.0, ls="--")[0]
        self.points = ax.plot([], [], "x", color="black", ms=7, mew=2)[0]
        self.text = panel.text(0.0, 0.8, "", fontsize=8, family="monospace", va="top", transform=panel.transAxes)
        self.duty = list(bars.barh([1, 0], [0.0, 0.0], height=0.7, color="tab:green"))
        self.all = [self.trail, *self.movers, self.beams, self.body, self.nose, self.to_goal, self.points,
                    self.text, *self.duty]
        for a in self.all:
            a.set_animated(True)

    def update(self, frames: list[Frame], prev: int, i: int, trail: tuple[list[float], list[float]]) -> None:
        """Draw tick ``i``; contacts count from every tick since the last drawn one, ``prev``,
        so that a skipped tick's contact still shows."""
        f, s = frames[i], self.scene
        window = frames[prev + 1: i + 1]
        x, y, th = f.pose if f.pose is not None else (0.0, 0.0, _LOCAL_HEADING)
        self.trail.set_data(trail[0][: i + 1], trail[1][: i + 1])
        for patch, (mx, my, mr) in zip(self.movers, f.movers):
            patch.set_center((mx, my))
            patch.set_radius(mr)
        self.beams.set_segments(self._beams(f, x, y, th))
        self.beams.set_colors([self.cmap(min(1.0, f.mm[self._sensor(j)] / s.max_mm)) for j in range(len(s.rays))])
        touch = any(w.flags & FLAG_CONTACT for w in window)
        points = next((w.contact_points for w in reversed(window) if w.contact_points), ())
        self.body.set_center((x, y))
        self.body.set_edgecolor("red" if touch else "navy")
        self.body.set_linewidth(2.5 if touch else 1.2)
        r = s.body_radius_m
        self.nose.set_data([x, x + r * math.cos(th)], [y, y + r * math.sin(th)])
        g = th + f.bearing / BAM_PER_RAD
        self.to_goal.set_data([x, x + BEARING_LINE_M * math.cos(g)], [y, y + BEARING_LINE_M * math.sin(g)])
        self.points.set_data([p[0] for p in points], [p[1] for p in points])
        self.text.set_text(_panel_text(f, s))
        for bar, d in zip(self.duty, f.duty):
            bar.set_width(d)
            bar.set_color("tab:green" if d >= 0 else "tab:orange")

    def _sensor(self, ray: int) -> int:
        """The sensor (0 left, 1 right) a ray belongs to: the rays come grouped, left first."""
        return ray * 2 // len(self.scene.rays)

    def _beams(self, f: Frame, x: float, y: float, th: float) -> list:
        c, s = math.cos(th), math.sin(th)
        segs = []
        for j, ((fx, fy), (dx, dy)) in enumerate(self.scene.rays):
            ax_, ay_ = x + c * fx - s * fy, y + s * fx + c * fy
            d = f.mm[self._sensor(j)] / 1000.0
            segs.append([(ax_, ay_), (ax_ + (c * dx - s * dy) * d, ay_ + (s * dx + c * dy) * d)])
        return segs


def _panel_text(f: Frame, s: Scene) -> str:
    deg = ((f.bearing + 32768) % 65536 - 32768) * 360.0 / 65536
    action = "-" if f.action is None else s.action_names[f.action] if f.action < len(s.action_names) else str(f.action)
    flags = [name for bit, name in FLAG_NAMES.items() if f.flags & bit]
    lines = [
        f"tick {f.tick:5d}  {f.time_s:6.2f} s",
        f"left  {f.mm[0]:4d} mm",
        f"right {f.mm[1]:4d} mm",
        f"bearing {deg:+5.0f} deg",
        f"state  {'-' if f.state is None else f.state}",
        f"action {action}",
        f"contacts {f.contacts}",
        f"flags  {', '.join(flags) if flags else '-'}",
    ]
    if f.reached:
        lines.append("goal reached")
    return "\n".join(lines)


def _limits(ax, rec: Recording) -> None:
    """A map sets its own limits; otherwise the path (or the lone robot's beams) is framed."""
    if rec.scene.size is not None:
        return
    poses = [f.pose for f in rec.frames if f.pose is not None]
    reach = rec.scene.max_mm / 1000.0 + 0.1
    if not poses:
        ax.set_xlim(-reach, reach)
        ax.set_ylim(-reach, reach)
        return
    xs, ys = [p[0] for p in poses], [p[1] for p in poses]
    cx, cy = (min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2
    half = max(max(xs) - min(xs), max(ys) - min(ys)) / 2 + reach
    ax.set_xlim(cx - half, cx + half)
    ax.set_ylim(cy - half, cy + half)


def render(rec: Recording, every: int) -> Iterator[np.ndarray]:
    """RGB frames (``HEIGHT_PX x WIDTH_PX x 3`` uint8) of every ``every``-th tick and the last."""
    plt, fig, ax, panel, bars = _figure(rec.scene)
    try:
        _limits(ax, rec)
        art = _Artists(rec.scene, ax, panel, bars, len(rec.frames[0].movers))
        trail = ([f.pose[0] for f in rec.frames if f.pose], [f.pose[1] for f in rec.frames if f.pose])

        def draw(prev: int, i: int) -> list:
            art.update(rec.frames, prev, i, trail)
            return art.all

        yield from blitted(fig, pick(len(rec.frames), every), draw)
    finally:
        plt.close(fig)


def blitted(fig, ticks: list[int], draw) -> Iterator[np.ndarray]:
    """The figure drawn once as the background; then per tick ``i`` (``prev``: the tick drawn
    before it, -1 at first) the background restored and the artists ``draw(prev, i)`` returns
    drawn over it: one RGB frame each."""
    canvas = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    prev = -1
    for i in ticks:
        canvas.restore_region(background)
        for a in draw(prev, i):
            fig.draw_artist(a)
        prev = i
        yield np.asarray(canvas.buffer_rgba())[:, :, :3].copy()
