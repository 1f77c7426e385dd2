"""The report's four figures as PNG bytes (matplotlib, Agg, fixed size and metadata)."""

from __future__ import annotations

import io
from typing import Sequence

from bvq.experiments.registry import LABELS

COLORS = {"qbv_int8": "tab:blue", "qbv_float": "tab:cyan", "classical_bv": "tab:red", "dwa": "tab:green",
          "astar": "tab:purple", "potential_fields": "tab:orange", "wall_follow": "tab:brown"}


def _fig(ncols: int, w: float = 4.2, h: float = 4.2):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(1, ncols, figsize=(w * ncols, h), squeeze=False)
    return plt, fig, list(axs[0])


def _png(plt, fig) -> bytes:
    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png", dpi=90, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def _world(ax, traj: dict) -> None:
    import matplotlib.patches as mp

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


def training_png(rows: Sequence[Sequence], title: str) -> bytes:
    """Fig. 1: the trainer's own curve renderer over its per-episode log."""
    from bvq.learn.curves import render_png

    return render_png(rows, title)


def dynamic_png(panels: list[tuple[int, dict[str, dict]]], command: str) -> bytes:
    """Fig. 2: per trial, each controller's path and the movers' paths (from the first run)."""
    plt, fig, axs = _fig(len(panels))
    for ax, (trial, by_ctrl) in zip(axs, panels):
        first = next(iter(by_ctrl.values()))
        _world(ax, first)
        movers = first["movers"]
        for k in range(len(movers[0]) if movers else 0):
            xs = [m[k][0] for m in movers]
            ys = [m[k][1] for m in movers]
            ax.plot(xs, ys, color="0.3", lw=0.6, ls=":")
            ax.plot([xs[0]], [ys[0]], "o", color="0.3", ms=3)
        for ctrl, tj in by_ctrl.items():
            xs = [p[0] for p in tj["poses"]]
            ys = [p[1] for p in tj["poses"]]
            ax.plot(xs, ys, color=COLORS.get(ctrl), lw=1.4,
                    label=f"{LABELS[ctrl]} ({'goal' if tj['success'] else 'fail'}, {tj['collisions']} coll.)")
        ax.set_title(f"dynamic, trial {trial} (movers dotted, shown for the first controller's run)", fontsize=8)
        ax.legend(fontsize=7, loc="lower right")
    fig.suptitle(f"Fig. 2 trajectories among 3 moving obstacles; {command}", fontsize=8)
    return _png(plt, fig)


def noise_png(rows: list[list], command: str) -> bytes:
    """Fig. 3: success rate (Wilson 95% CI) against the noise sigma, one line per controller."""
    plt, fig, axs = _fig(1, 6.0, 4.2)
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
    return _png(plt, fig)


def corridor_png(panels: list[tuple[int, dict[str, dict]]], command: str) -> bytes:
    """Fig. 4: corridor paths of the chosen controllers, with each run's curvature variance."""
    plt, fig, axs = _fig(len(panels))
    for ax, (trial, by_ctrl) in zip(axs, panels):
        _world(ax, next(iter(by_ctrl.values())))
        for ctrl, tj in by_ctrl.items():
            xs = [p[0] for p in tj["poses"]]
            ys = [p[1] for p in tj["poses"]]
            ax.plot(xs, ys, color=COLORS.get(ctrl), lw=1.4,
                    label=f"{LABELS[ctrl]}: κ var {tj['curvature_var']:.2f}, {'goal' if tj['success'] else 'fail'}")
        ax.set_title(f"corridor, trial {trial}", fontsize=8)
        ax.legend(fontsize=7, loc="lower right")
    fig.suptitle(f"Fig. 4 warehouse corridor; {command}", fontsize=8)
    return _png(plt, fig)
