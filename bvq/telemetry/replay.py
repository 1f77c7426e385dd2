"""``bvq monitor --replay``: a recorded run as a timeline figure (state, action, distances)."""

from __future__ import annotations

import io
import os

from bvq import atomic
from bvq.errors import BvqError
from bvq.telemetry.csvlog import read_log


def plot_timeline(log: str | os.PathLike, out: str | os.PathLike, action_names: list[str] | None = None) -> int:
    """Write a PNG of the log; returns the number of frames plotted."""
    import matplotlib  # deferred: matplotlib loads only when a timeline is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = read_log(log)
    n = len(c["seq"])
    if n == 0:
        raise BvqError(f"{log}: the log has no frames to plot")
    t0 = c["time_ms"][0]
    t = [(x - t0) / 1000.0 for x in c["time_ms"]]
    fig, ax = plt.subplots(3, 1, figsize=(10, 7), sharex=True, constrained_layout=True)
    ax[0].plot(t, c["mm_l"], label="left", lw=1)
    ax[0].plot(t, c["mm_r"], label="right", lw=1)
    ax[0].set_ylabel("distance (mm)")
    ax[0].legend(loc="upper right")
    ax[1].step(t, c["state"], where="post", lw=1, color="tab:purple")
    ax[1].set_ylabel("state")
    ax[2].step(t, c["action"], where="post", lw=1, color="tab:green")
    ax[2].set_ylabel("action")
    if action_names:
        ax[2].set_yticks(range(len(action_names)), action_names)
    contact = [ti for ti, f in zip(t, c["flags"]) if int(f) & 1]
    for ti in contact:
        ax[0].axvline(ti, color="red", alpha=0.2, lw=0.5)
    ax[2].set_xlabel("robot time (s)")
    fig.suptitle(f"bvq telemetry: {os.path.basename(str(log))}, {n} frames"
                 + (f", {len(contact)} with contact" if contact else ""))
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    plt.close(fig)
    atomic.write_bytes(out, buf.getvalue())
    return n
