"""The experiment report's four figures and ``bvq energy report``'s chart, as PNG bytes
(matplotlib, Agg, fixed size and metadata, so the same numbers give the same bytes)."""

from __future__ import annotations

import io
import math
import textwrap
from typing import Sequence

from bvq.experiments.registry import LABELS
from bvq.learn.curves import render_png
from bvq.sim.power import DEFAULT_MODEL, PAPER_BATTERY_LIFE_H

COLORS = {"qbv_int8": "tab:blue", "qbv_float": "tab:cyan", "classical_bv": "tab:red", "dwa": "tab:green",
          "astar": "tab:purple", "potential_fields": "tab:orange", "wall_follow": "tab:brown"}


def new_figure(ncols: int, w: float = 4.2, h: float = 4.2, **kw):
    """``(pyplot, figure, axes)``: ``ncols`` panels side by side, drawn off-screen (Agg)."""
    import matplotlib  # deferred, here and below: matplotlib loads only when a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(1, ncols, figsize=(w * ncols, h), squeeze=False, **kw)
    return plt, fig, list(axs[0])


def png_bytes(plt, fig, dpi: int = 90, rect=None) -> bytes:
    """The figure as PNG bytes without metadata (the same figure gives the same bytes); closes it."""
    buf = io.BytesIO()
    fig.tight_layout(rect=rect)
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def draw_world(ax, traj: dict) -> None:
    """The arena, its obstacles and the goal of a recorded trajectory, on ``ax`` in metres."""
    import matplotlib.patches as mp  # deferred, as in new_figure

    w, h = traj["size"]
    ax.add_patch(mp.Rectangle((0, 0), w, h, fill=False, lw=1.5, color="k"))
    for x0, y0, x1, y1 in traj["rects"]:
        ax.add_patch(mp.Rectangle((x0, y0), x1 - x0, y1 - y0, color="0.6"))
    gx, gy = traj["goal"]
    ax.add_patch(mp.Circle((gx, gy), traj["goal_radius"], color="gold", alpha=0.5))
    ax.plot([gx], [gy], "k*", ms=10)
    ax.set_xlim(-0.05, w + 0.05)
    ax.set_ylim(-0.05, h + 0.05)
    ax.set_aspect("equal")


def _paths(ax, by_ctrl: dict[str, dict], note) -> None:
    """Each controller's path in its colour, labelled with its name followed by ``note(trajectory)``."""
    for ctrl, tj in by_ctrl.items():
        xs = [p[0] for p in tj["poses"]]
        ys = [p[1] for p in tj["poses"]]
        ax.plot(xs, ys, color=COLORS.get(ctrl), lw=1.4, label=LABELS[ctrl] + note(tj))


def training_png(rows: Sequence[Sequence], title: str) -> bytes:
    """Fig. 1: the trainer's own curve renderer over its per-episode log."""
    return render_png(rows, title)


def dynamic_png(panels: list[tuple[int, dict[str, dict]]], command: str) -> bytes:
    """Fig. 2: per trial, each controller's path and the movers' paths (from the first run)."""
    plt, fig, axs = new_figure(len(panels))
    for ax, (trial, by_ctrl) in zip(axs, panels):
        first = next(iter(by_ctrl.values()))
        draw_world(ax, first)
        movers = first["movers"]
        for k in range(len(movers[0]) if movers else 0):
            xs = [m[k][0] for m in movers]
            ys = [m[k][1] for m in movers]
            ax.plot(xs, ys, color="0.3", lw=0.6, ls=":")
            ax.plot([xs[0]], [ys[0]], "o", color="0.3", ms=3)
        _paths(ax, by_ctrl, lambda tj: f" ({'goal' if tj['success'] else 'fail'}, {tj['collisions']} coll.)")
        ax.set_title(f"dynamic, trial {trial} (movers dotted, shown for the first controller's run)", fontsize=8)
        ax.legend(fontsize=7, loc="lower right")
    fig.suptitle(f"Fig. 2 trajectories among 3 moving obstacles; {command}", fontsize=8)
    return png_bytes(plt, fig)


def noise_png(rows: list[list], command: str) -> bytes:
    """Fig. 3: success rate (Wilson 95% CI) against the noise sigma, one line per controller."""
    plt, fig, axs = new_figure(1, 6.0, 4.2)
    ax = axs[0]
    by: dict[str, list] = {}
    for r in rows:
        by.setdefault(r[1], []).append(r)
    for ctrl, rs in by.items():
        x = [r[0] for r in rs]
        y = [100 * r[3] for r in rs]
        lo = [max(0.0, 100 * (r[3] - r[4])) for r in rs]
        hi = [max(0.0, 100 * (r[5] - r[3])) for r in rs]
        ax.errorbar(x, y, yerr=[lo, hi], marker="o", capsize=3, color=COLORS.get(ctrl), label=LABELS[ctrl])
    ax.set_xlabel("sensor noise σ (% of the distance)")
    ax.set_ylabel("success rate (%)")
    ax.set_ylim(0, 105)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"Fig. 3 success vs noise; {command}", fontsize=8)
    return png_bytes(plt, fig)


def corridor_png(panels: list[tuple[int, dict[str, dict]]], command: str) -> bytes:
    """Fig. 4: corridor paths of the chosen controllers, with each run's curvature variance."""
    plt, fig, axs = new_figure(len(panels))
    for ax, (trial, by_ctrl) in zip(axs, panels):
        draw_world(ax, next(iter(by_ctrl.values())))
        _paths(ax, by_ctrl, lambda tj: f": κ var {tj['curvature_var']:.2f}, {'goal' if tj['success'] else 'fail'}")
        ax.set_title(f"corridor, trial {trial}", fontsize=8)
        ax.legend(fontsize=7, loc="lower right")
    fig.suptitle(f"Fig. 4 warehouse corridor; {command}", fontsize=8)
    return png_bytes(plt, fig)


def energy_png(cells: list[dict], scenarios: Sequence[str], labels: Sequence[str], caption: str) -> bytes:
    """``bvq energy report``: energy per episode split into electronics and motors; mean power
    against the power the paper's ~6 h would need from this pack. The legend and the wrapped
    caption sit below both panels, so neither covers a bar nor runs off the page."""
    lines = textwrap.wrap(caption, 200)
    ncol = 3
    plt, fig, (ax, bx) = new_figure(2, 5.5, 4.4 + 0.16 * math.ceil(len(labels) / ncol) + 0.1 * len(lines),
                              width_ratios=[3, 2])
    w = 0.8 / len(labels)
    by = {(r["controller"], r["scenario"]): r for r in cells}
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, lab in enumerate(labels):
        xs = [j + (k - (len(labels) - 1) / 2) * w for j in range(len(scenarios))]
        rows = [by[(lab, sc)] for sc in scenarios]
        tot = [r["energy_j"][0] for r in rows]
        mot = [r["motor_energy_j"] for r in rows]
        err = [[r["energy_j"][0] - r["energy_j"][1] for r in rows], [r["energy_j"][2] - r["energy_j"][0] for r in rows]]
        c = colors[k % len(colors)]
        ax.bar(xs, [t - m for t, m in zip(tot, mot)], w, color=c, alpha=0.45)
        ax.bar(xs, mot, w, bottom=[t - m for t, m in zip(tot, mot)], color=c, yerr=err, capsize=2, label=lab)
        bx.bar(xs, [r["mean_power_w"] for r in rows], w, color=c)
    ax.set_xticks(range(len(scenarios)), scenarios)
    ax.set_ylabel("electrical energy per episode (J)")
    ax.set_title("Energy per episode (pale: electronics, solid: motors; 95% CI of the total)", fontsize=9)
    need = DEFAULT_MODEL.battery.usable_wh / PAPER_BATTERY_LIFE_H
    bx.axhline(need, color="k", ls="--", lw=1)
    bx.text(len(scenarios) - 0.5, need, f"paper's ~{PAPER_BATTERY_LIFE_H:g} h", ha="right", va="bottom", fontsize=7)
    bx.axhline(DEFAULT_MODEL.p_const_w, color="0.5", ls=":", lw=1)
    bx.text(-0.45, DEFAULT_MODEL.p_const_w, "electronics alone", ha="left", va="bottom", fontsize=7,
            color="0.3", bbox={"facecolor": "white", "edgecolor": "none", "pad": 1})
    bx.set_xticks(range(len(scenarios)), scenarios)
    bx.set_ylabel("mean electrical power (W)")
    top = max(need, max(r["mean_power_w"] for r in cells)) * 1.1
    bx.set_ylim(0.0, top)
    tw = bx.twinx()
    tw.set_ylim(0.0, top)
    hours = [h for h in (4, 5, 6, 8, 10, 12, 16, 24) if DEFAULT_MODEL.battery.usable_wh / h < top]
    tw.set_yticks([DEFAULT_MODEL.battery.usable_wh / h for h in hours], [f"{h} h" for h in hours])
    tw.set_ylabel(f"battery life, {DEFAULT_MODEL.battery.name}, 80% usable", fontsize=8)
    bx.set_title("Mean power and battery life", fontsize=9)
    # bottom up: the caption's lines, then the legend, then the panels (heights in figure fractions)
    cap_h = (len(lines) * 7.5 + 4) / (fig.get_figheight() * 72.0)
    fig.text(0.01, 0.01, "\n".join(lines), fontsize=6, color="0.4", va="bottom", linespacing=1.25)
    leg = fig.legend(*ax.get_legend_handles_labels(), fontsize=7, ncol=ncol, loc="lower center",
                     bbox_to_anchor=(0.5, 0.01 + cap_h), frameon=False)
    leg_h = leg.get_window_extent(fig.canvas.get_renderer()).height / fig.bbox.height
    return png_bytes(plt, fig, dpi=120, rect=(0, 0.01 + cap_h + leg_h, 1, 1))
