"""Training curves in the style of the paper's Figure 1: (a) Q-value convergence, (b) reward trend.

(a) plots the mean greedy value ``mean_s max_a Q(s, a)`` and, on a second axis, the mean
absolute Q update per step (log scale), which falls to the floor set by alpha and the final
epsilon once the table has converged; (b) plots the episode reward with its sliding-window
mean, marks the detected plateau and shows the success rate over the same window.
"""

from __future__ import annotations

import io
from typing import Sequence

from bvq.learn.qlearn import EpisodeLog


def _moving(xs: Sequence[float], w: int) -> list[float]:
    out, acc = [], 0.0
    for i, x in enumerate(xs):
        acc += x
        if i >= w:
            acc -= xs[i - w]
        out.append(acc / min(i + 1, w))
    return out


def render_png(rows: Sequence[EpisodeLog], title: str, window: int = 200,
               plateau: int | None = None) -> bytes:
    import matplotlib  # deferred: matplotlib loads only when a curve is drawn

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    ep = [r.episode for r in rows]
    reward = [r.reward for r in rows]
    success = [100.0 * r.success for r in rows]
    qmean = [r.q_mean for r in rows]
    qdelta = [max(1e-9, r.q_delta) for r in rows]
    stab = [r.stability_pct for r in rows]

    fig = Figure(figsize=(11, 4.2), dpi=110)
    ax1, ax2 = fig.subplots(1, 2)
    ax1.plot(ep, qmean, color="tab:blue", lw=1.2, label="mean max_a Q(s,a)")
    ax1.set_xlabel("episode")
    ax1.set_ylabel("mean greedy Q-value", color="tab:blue")
    ax1b = ax1.twinx()
    ax1b.plot(ep, _moving(qdelta, window), color="tab:red", lw=1.0, label="mean |dQ| per update")
    ax1b.set_yscale("log")
    ax1b.set_ylabel(f"mean |dQ| per update ({window}-ep. mean)", color="tab:red")
    ax1.plot(ep, [s / 100.0 * (max(qmean) if qmean and max(qmean) > 0 else 1.0) for s in stab],
             color="tab:green", lw=0.8, ls="--", label="greedy stability (scaled)")
    ax1.set_title("(a) Q-value convergence")
    ax1.legend(loc="lower right", fontsize=7)

    ax2.plot(ep, reward, color="0.75", lw=0.4, label="episode reward")
    ax2.plot(ep, _moving(reward, window), color="tab:blue", lw=1.5, label=f"{window}-episode mean")
    if plateau is not None:
        ax2.axvline(plateau, color="tab:orange", ls=":", label=f"plateau (episode {plateau})")
    ax2.set_xlabel("episode")
    ax2.set_ylabel("episode reward")
    ax2b = ax2.twinx()
    ax2b.plot(ep, _moving(success, window), color="tab:green", lw=1.0, label="success % (window)")
    ax2b.set_ylim(0, 100)
    ax2b.set_ylabel("success rate, %", color="tab:green")
    ax2.set_title("(b) Reward trend")
    ax2.legend(loc="lower right", fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    return buf.getvalue()




def render_comparison(logs: dict[str, Sequence[EpisodeLog]], title: str, window: int = 200,
                      bold: Sequence[str] = ()) -> bytes:
    """Success rate and collisions per episode over training, one line per variant (docs/training.md).

    Both are means over full ``window``-episode windows of the exploring agent (epsilon falls
    to 0.1), so they sit below what the greedy table reaches in evaluation. ``bold`` variants
    (the hybrids) are drawn thick, the rest thin, so a dozen lines stay readable.
    """
    import matplotlib  # deferred: matplotlib loads only when a curve is drawn

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4.6), dpi=110)
    ax1, ax2 = fig.subplots(1, 2)
    for i, (name, rows) in enumerate(logs.items()):
        ep = [r.episode for r in rows][window - 1:]
        thick = name in bold
        style = {"lw": 1.8 if thick else 0.9, "alpha": 1.0 if thick else 0.75, "color": f"C{i % 10}",
                 "ls": "-" if i < 10 else "--", "label": name}
        ax1.plot(ep, _moving([100.0 * r.success for r in rows], window)[window - 1:], **style)
        ax2.plot(ep, _moving([float(r.collisions) for r in rows], window)[window - 1:], **style)
    ax1.set_ylim(0, 100)
    ax1.set_xlabel("episode")
    ax1.set_ylabel(f"success rate, % ({window}-episode mean)")
    ax1.set_title("(a) goals reached while training")
    ax2.set_xlabel("episode")
    ax2.set_ylabel(f"collisions per episode ({window}-episode mean)")
    ax2.set_yscale("log")
    ax2.set_title("(b) collisions while training")
    ax1.legend(loc="upper left", fontsize=7, ncol=3)  # the upper half of (a) is empty
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    return buf.getvalue()
