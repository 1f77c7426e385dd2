"""Draws an :class:`~bvq.viz.arena_sources.ArenaRecording`: every robot in its own colour with
its path, its beams (red near, green far, out to what each sensor reports), its heading, a dashed
line along its goal bearing and its goal zone; its outline turns red on a contact. The panel
lists each robot's state, action, contacts and arrival. Same size, blitting and palette rules as
:mod:`bvq.viz.render` (480 x 320 px, the same recording always the same pixels)."""

from __future__ import annotations

import math
from typing import Iterator

import numpy as np

from bvq.sim.world import BAM_PER_RAD
from bvq.telemetry.fields import FLAG_CONTACT
from bvq.viz.arena_sources import ArenaRecording
from bvq.viz.render import BEARING_LINE_M, DPI, HEIGHT_PX, WIDTH_PX, blitted, pick
from bvq.viz.scene import Frame, Scene

COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")


def _figure(rec: ArenaRecording):
    import matplotlib  # deferred, here and below: matplotlib loads only when a frame is drawn

    matplotlib.use("Agg")
    import matplotlib.patches as mp
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(WIDTH_PX / DPI, HEIGHT_PX / DPI), dpi=DPI)
    ax = fig.add_axes((0.0, 0.0, HEIGHT_PX / WIDTH_PX, 1.0))
    panel = fig.add_axes((0.68, 0.02, 0.31, 0.96))
    panel.set_axis_off()
    panel.text(0.0, 1.0, rec.title, fontsize=7, va="top", wrap=True, transform=panel.transAxes)
    first = rec.scenes[0]
    w, h = first.size
    ax.add_patch(mp.Rectangle((0, 0), w, h, fill=False, lw=1.5, color="k"))
    for x0, y0, x1, y1 in first.rects:
        ax.add_patch(mp.Rectangle((x0, y0), x1 - x0, y1 - y0, color="0.6"))
    for k, s in enumerate(rec.scenes):
        colour = COLOURS[k % len(COLOURS)]
        ax.add_patch(mp.Circle(s.goal, s.goal_radius_m, color=colour, alpha=0.25))
        ax.plot([s.goal[0]], [s.goal[1]], "*", color=colour, ms=8)
    ax.set_xlim(-0.05, w + 0.05)
    ax.set_ylim(-0.05, h + 0.05)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    return plt, fig, ax, panel


class _Robot:
    """One robot's moving parts, created once and updated in place."""

    def __init__(self, ax, scene: Scene, colour: str, cmap):
        import matplotlib.patches as mp  # deferred, as in _figure
        from matplotlib.collections import LineCollection

        self.scene, self.cmap = scene, cmap
        self.trail = ax.plot([], [], color=colour, lw=1.0, alpha=0.7)[0]
        self.beams = ax.add_collection(LineCollection([], linewidths=1.5))
        self.body = ax.add_patch(mp.Circle((0, 0), scene.body_radius_m, facecolor=colour, alpha=0.8, lw=1.2))
        self.nose = ax.plot([], [], color="black", lw=1.2)[0]
        self.to_goal = ax.plot([], [], color=colour, lw=0.8, ls="--")[0]
        self.all = [self.trail, self.beams, self.body, self.nose, self.to_goal]
        for a in self.all:
            a.set_animated(True)  # drawn per frame, never into the background

    def update(self, f: Frame, touch: bool, trail: tuple[list[float], list[float]]) -> None:
        s = self.scene
        x, y, th = f.pose
        self.trail.set_data(*trail)
        c, sn = math.cos(th), math.sin(th)
        segs, colours = [], []
        for j, ((fx, fy), (dx, dy)) in enumerate(s.rays):
            side = j * 2 // len(s.rays)
            ax_, ay_ = x + c * fx - sn * fy, y + sn * fx + c * fy
            d = f.mm[side] / 1000.0
            segs.append([(ax_, ay_), (ax_ + (c * dx - sn * dy) * d, ay_ + (sn * dx + c * dy) * d)])
            colours.append(self.cmap(min(1.0, f.mm[side] / s.max_mm)))
        self.beams.set_segments(segs)
        self.beams.set_colors(colours)
        self.body.set_center((x, y))
        self.body.set_edgecolor("red" if touch else "black")
        self.body.set_linewidth(2.5 if touch else 1.0)
        r = s.body_radius_m
        self.nose.set_data([x, x + r * c], [y, y + r * sn])
        g = th + f.bearing / BAM_PER_RAD
        self.to_goal.set_data([x, x + BEARING_LINE_M * math.cos(g)], [y, y + BEARING_LINE_M * math.sin(g)])


def _panel_text(frames: tuple[Frame, ...], scenes: tuple[Scene, ...]) -> str:
    f0 = frames[0]
    lines = [f"tick {f0.tick:5d}  {f0.time_s:6.2f} s", "robot state action contacts"]
    for k, (f, s) in enumerate(zip(frames, scenes)):
        action = "-" if f.action is None else s.action_names[f.action][:10] if f.action < len(s.action_names) \
            else str(f.action)
        state = "-" if f.state is None else str(f.state)
        lines.append(f"{k:>2} {state:>5} {action:<10} {f.contacts:2d}{'  goal' if f.reached else ''}")
    return "\n".join(lines)


def render_arena(rec: ArenaRecording, every: int) -> Iterator[np.ndarray]:
    """RGB frames (``HEIGHT_PX x WIDTH_PX x 3`` uint8) of every ``every``-th tick and the last."""
    import matplotlib  # deferred, as in _figure

    plt, fig, ax, panel = _figure(rec)
    try:
        cmap = matplotlib.colormaps["RdYlGn"]
        robots = [_Robot(ax, s, COLOURS[k % len(COLOURS)], cmap) for k, s in enumerate(rec.scenes)]
        text = panel.text(0.0, 0.86, "", fontsize=7, family="monospace", va="top", transform=panel.transAxes,
                          animated=True)
        paths = [([fs[k].pose[0] for fs in rec.frames], [fs[k].pose[1] for fs in rec.frames])
                 for k in range(len(robots))]

        def draw(prev: int, i: int) -> list:
            window = rec.frames[prev + 1: i + 1]
            for k, r in enumerate(robots):
                touch = any(fs[k].flags & FLAG_CONTACT for fs in window)
                r.update(rec.frames[i][k], touch, (paths[k][0][: i + 1], paths[k][1][: i + 1]))
            text.set_text(_panel_text(rec.frames[i], rec.scenes))
            return [a for r in robots for a in r.all] + [text]

        yield from blitted(fig, pick(len(rec.frames), every), draw)
    finally:
        plt.close(fig)
