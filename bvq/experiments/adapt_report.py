"""The online study's outputs: summary.csv, target.csv, trials.csv, fig_online.png, report.md."""

from __future__ import annotations

from pathlib import Path

from bvq import atomic
from bvq.experiments import trials as tr
from bvq.experiments.adapt import BV, BV_CAL, FROZEN, NOMINAL, Jobs, Study, arm, robots, slug
from bvq.experiments.figures import new_figure, png_bytes
from bvq.experiments.report import csv_text
from bvq.stats import format_p, mean_ci95, welch, wilson_ci95

SUMMARY_HEADER = ["robot", "arm", "episodes_learned", "n", "success", "success_lo", "success_hi", "contacts",
                  "contacts_lo", "contacts_hi", "p_success_vs_frozen", "p_contacts_vs_frozen"]
TARGET_HEADER = ["robot", "success_loss_pts", "contacts_gain_pct", "affected", "best_k_le_100", "recovered_pct",
                 "p", "met"]


def _ms(results: dict, specs: list[dict]) -> list[dict]:
    return [results[tr.key_of(x)]["metrics"] for x in specs]


def arms(s: Study, j: Jobs) -> list[tuple[str, int | None]]:
    cal = [(BV_CAL, None)] if (NOMINAL, BV_CAL) in j.arms else []
    return [(BV, None), *cal, (FROZEN, 0)] + [(arm(learner, k), k) for learner in s.learners for k in s.episodes]


def judged(s: Study, row: list) -> bool:
    """Whether a summary row is the frozen table's or the judged (first) learner's."""
    return row[1] == FROZEN or row[1] in {arm(s.learners[0], k) for k in s.episodes}


def summary(s: Study, j: Jobs, results: dict) -> list[list]:
    rows = []
    for name, _ in robots(s):
        frozen = _ms(results, j.arms[name, FROZEN])
        for label, k in arms(s, j):
            ms = _ms(results, j.arms[name, label])
            n, ok = len(ms), sum(m["success"] for m in ms)
            lo, hi = wilson_ci95(ok, n)
            c, clo, chi = mean_ci95([m["collisions"] for m in ms])
            ps = pc = float("nan")
            if label != FROZEN:
                ps = welch([float(m["success"]) for m in ms], [float(m["success"]) for m in frozen]).p
                pc = welch([m["collisions"] for m in ms], [m["collisions"] for m in frozen]).p
            rows.append([name, label, "" if k is None else k, n, ok / n, lo, hi, c, clo, chi, ps, pc])
    return rows


def targets(s: Study, rows: list[list]) -> list[list]:
    """Per perturbed robot: is it hurt (>= 5 points of success or >= 20 % more contacts than the
    frozen table on the nominal robot), and does the judged learner within 100 episodes win back
    half of it at p < 0.05 (Welch, against the frozen table, on the metric that was lost)?"""
    at = {(r[0], r[1]): r for r in rows}
    nom = at[NOMINAL, FROZEN]
    out = []
    for name, _ in robots(s)[1:]:
        fr = at[name, FROZEN]
        loss = 100 * (nom[4] - fr[4])
        gain = 100 * (fr[7] - nom[7]) / nom[7] if nom[7] > 0 else (float("inf") if fr[7] > 0 else 0.0)
        affected = loss >= 5 or gain >= 20
        best = (None, float("nan"), float("nan"), False)
        for k in (k for k in s.episodes if k <= 100):
            r = at[name, arm(s.learners[0], k)]
            if loss >= 5:
                rec, p = (r[4] - fr[4]) / (nom[4] - fr[4]), r[10]
            else:
                rec, p = ((fr[7] - r[7]) / (fr[7] - nom[7]) if fr[7] > nom[7] else 0.0), r[11]
            ok = affected and rec >= 0.5 and p < 0.05
            if best[0] is None or ok and not best[3] or (ok == best[3] and rec > best[1]):
                best = (k, rec, p, ok)
        out.append([name, loss, gain, affected, "" if best[0] is None else best[0], 100 * best[1], best[2],
                    affected and best[3]])
    return out


def figure(s: Study, rows: list[list], command: str) -> bytes:
    """Success and contacts against episodes learned (0 = the frozen table), one line per robot
    (labelled by the name's head: a drawn robot's errors are in the report)."""
    plt, fig, (ax_s, ax_c) = new_figure(2, w=5.6, h=4.6)
    for ax in (ax_s, ax_c):  # up to 20 robots, each its own colour
        ax.set_prop_cycle(color=plt.cm.tab20.colors)
    for name, _ in robots(s):
        rs = [r for r in rows if r[0] == name and judged(s, r)]
        x = [r[2] for r in rs]
        style = dict(color="k", lw=2.2, zorder=5) if name == NOMINAL else dict(lw=1, alpha=0.85)
        ax_s.plot(x, [100 * r[4] for r in rs], marker="o", ms=3, label=name.split(":")[0], **style)
        ax_c.plot(x, [r[7] for r in rs], marker="o", ms=3, **style)
    for ax, lab in ((ax_s, "success %"), (ax_c, "contacts per episode")):
        ax.set_xscale("symlog", linthresh=25)
        ax.set_xticks([0, *s.episodes], [str(k) for k in (0, *s.episodes)])
        ax.set(xlabel="episodes learned (0 = frozen table)", ylabel=lab)
        ax.grid(alpha=0.3)
    ax_s.set_title(f"success ({s.trials} unseen layouts per point; learner: {s.learners[0]})")
    ax_c.set_title("contacts")
    fig.legend(*ax_s.get_legend_handles_labels(), loc="lower center", ncol=5, fontsize=7, frameon=False)
    fig.suptitle(command, fontsize=7)
    return png_bytes(plt, fig, rect=(0, 0.13, 1, 0.95))


def markdown(s: Study, rows: list[list], tgt: list[list], command: str) -> str:
    lines = [f"# Online learning on perturbed robots\n\n`{command}`\n",
             f"{s.robots} perturbed robots (seed {s.robot_seed}, harshness {s.harsh:g}) and the nominal one; "
             f"each arm on the same {s.trials} unseen layouts (eval seed {s.eval_seed}). Learning: the board's "
             f"fixed-point learner (alpha {s.learn.alpha:g}, gamma {s.learn.gamma:g}, epsilon {s.learn.epsilon:g}) "
             f"from the {'zero' if s.learn.zeros else 'exported int8'} table, on training layouts; learners "
             f"{', '.join(s.learners)} (each name says what it learns: the table, the wheel trim, the Sharp "
             f"floors; the target is judged on {s.learners[0]}).\n",
             "| robot | arm | success % [95% CI] | contacts/ep [95% CI] | p success | p contacts |", "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r[0]} | {r[1]} | {100 * r[4]:.0f} [{100 * r[5]:.0f}, {100 * r[6]:.0f}] | "
                     f"{r[7]:.2f} [{r[8]:.2f}, {r[9]:.2f}] | {format_p(r[10])} | {format_p(r[11])} |")
    lines += ["", "Target (robots the frozen table loses >= 5 points of success or >= 20 % more contacts on: "
              "learning wins back at least half within 100 episodes, p < 0.05):", "",
              "| robot | success loss, points | contacts gain % | hurt | best K <= 100 | recovered % | p | met |",
              "|---|---|---|---|---|---|---|---|"]
    for t in tgt:
        lines.append(f"| {t[0]} | {t[1]:.0f} | {t[2]:.0f} | {'yes' if t[3] else 'no'} | {t[4]} | {t[5]:.0f} | "
                     f"{format_p(t[6])} | {'yes' if t[7] else 'no'} |")
    hurt = [t for t in tgt if t[3]]
    lines += ["", f"{len(hurt)} robot(s) hurt; the target met on {sum(t[7] for t in hurt)} of them.",
              "", "Files: summary.csv, target.csv, trials.csv, fig_online.png, policies/ (each robot's table "
              f"after {s.episodes[-1]} episodes)."]
    return "\n".join(lines) + "\n"


def write(s: Study, j: Jobs, results: dict, trained: dict, out: Path, command: str) -> None:
    rows = summary(s, j, results)
    tgt = targets(s, rows)
    trial_rows = [[name, arm, i, x["layout_seed"], m["success"], m["collisions"], m["time_s"]]
                  for (name, arm), specs in j.arms.items() for i, x in enumerate(specs)
                  for m in [results[tr.key_of(x)]["metrics"]]]
    files: dict[Path, str | bytes] = {
        out / "summary.csv": csv_text(rows, SUMMARY_HEADER),
        out / "target.csv": csv_text(tgt, TARGET_HEADER),
        out / "trials.csv": csv_text(trial_rows, ["robot", "arm", "trial", "layout_seed", "success", "collisions",
                                              "time_s"]),
        out / "fig_online.png": figure(s, rows, command),
        out / "report.md": markdown(s, rows, tgt, command),
    }
    last = arm(s.learners[0], s.episodes[-1])
    for name, _ in robots(s):
        pid = j.arms[name, last][0]["policy"]
        files[out / "policies" / f"{slug(name)}.json"] = trained[pid]["policy"]
    atomic.write_all(files)
