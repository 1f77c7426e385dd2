"""The geometry study's outputs: CSVs, the figure, the chosen tables and ``report.md``."""

from __future__ import annotations

from pathlib import Path

from bvq import atomic
from bvq.experiments import trials as tr
from bvq.experiments.geometry import BV_SHIPPED, BV_TUNED, Chosen, Geometry, Stage1, Study
from bvq.experiments.figures import new_figure, png_bytes
from bvq.experiments.report import csv_text
from bvq.stats import format_p, mean_ci95, welch, wilson_ci95

SUMMARY_HEADER = ["geometry", "beam", "angle_deg", "arm", "n", "success", "success_lo", "success_hi",
                  "contacts", "contacts_lo", "contacts_hi", "time_s", "welch_t", "welch_p", "chosen"]


def _metrics(results: dict, specs: list[dict]) -> list[dict]:
    return [results[tr.key_of(x)]["metrics"] for x in specs]


def arms(s: Study) -> list[str]:
    return [BV_TUNED, BV_SHIPPED, *s.variants]


def _chosen(s: Study, ch: Chosen, gid: str, arm: str) -> str:
    if arm == BV_TUNED:
        g = s.gains.points()[ch.gains[gid].index]
        return " ".join(f"{k}={v:g}" for k, v in g.items())
    if arm == BV_SHIPPED:
        return "shipped gains"
    return f"seed {s.seeds[ch.tables[gid, arm].index]}"


def summary(s: Study, geos: list[Geometry], ch: Chosen, test: dict, results: dict) -> list[list]:
    """One row per (geometry, arm): test success, contacts, time; Welch on contacts vs the re-tuned BV."""
    rows = []
    for g in geos:
        ref = [m["collisions"] for m in _metrics(results, test[g.gid, BV_TUNED])]
        for arm in arms(s):
            ms = _metrics(results, test[g.gid, arm])
            n, ok = len(ms), sum(m["success"] for m in ms)
            lo, hi = wilson_ci95(ok, n)
            c, clo, chi = mean_ci95([m["collisions"] for m in ms])
            times = [m["time_s"] for m in ms if m["success"]]
            w = welch([m["collisions"] for m in ms], ref) if arm != BV_TUNED else None
            rows.append([g.gid, g.beam, g.angle, arm, n, ok / n, lo, hi, c, clo, chi,
                         sum(times) / len(times) if times else float("nan"),
                         w.t if w else float("nan"), w.p if w else float("nan"), _chosen(s, ch, g.gid, arm)])
    return rows


def validation_rows(s: Study, geos: list[Geometry], ch: Chosen) -> tuple[list, list]:
    pts = s.gains.points()
    gains = [[g.gid, *pts[i].values(), ok / n, c, i == ch.gains[g.gid].index]
             for g in geos for i in range(len(pts)) for ok, c, n in [ch.gain_rows[g.gid, i]]]
    tables = [[g.gid, v, seed, ok / n, c, k == ch.tables[g.gid, v].index]
              for g in geos for v in s.variants for k, seed in enumerate(s.seeds)
              for ok, c, n in [ch.table_rows[g.gid, v, seed]]]
    return gains, tables


def trial_rows(s: Study, geos: list[Geometry], test: dict, results: dict) -> list[list]:
    return [[g.gid, arm, i, x["layout_seed"], m["success"], m["collisions"], m["time_s"]]
            for g in geos for arm in arms(s) for i, x in enumerate(test[g.gid, arm])
            for m in [results[tr.key_of(x)]["metrics"]]]


def figure(s: Study, rows: list[list], command: str) -> bytes:
    """Contacts per episode and success against the mount angle: one line per arm, ray solid and
    cone dashed, 95 % intervals as bars."""
    plt, fig, (ax_c, ax_s) = new_figure(2, w=5.2, h=4.0)
    colors = {BV_TUNED: "tab:red", BV_SHIPPED: "tab:gray"}
    palette = iter(["tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:cyan"])
    for arm in arms(s):
        colors.setdefault(arm, next(palette, "k"))
        for beam, style in (("ray", "-"), ("cone", "--")):
            rs = sorted((r for r in rows if r[3] == arm and r[1] == beam), key=lambda r: r[2])
            if not rs:
                continue
            x = [r[2] for r in rs]
            lab = f"{arm}, {beam}"
            ax_c.errorbar(x, [r[8] for r in rs], yerr=[[r[8] - r[9] for r in rs], [r[10] - r[8] for r in rs]],
                          ls=style, marker="o", ms=4, capsize=3, color=colors[arm], label=lab)
            ax_s.errorbar(x, [100 * r[5] for r in rs], yerr=[[100 * (r[5] - r[6]) for r in rs],
                                                             [100 * (r[7] - r[5]) for r in rs]],
                          ls=style, marker="o", ms=4, capsize=3, color=colors[arm], label=lab)
    ax_c.set(xlabel="sensor mount and look angle, +- deg", ylabel="contacts per episode",
             title=f"contacts ({s.trials} unseen layouts" + (f"; {s.screen_trials} off the recommended"
                                                             " geometry)" if s.screen_trials else ")"))
    ax_s.set(xlabel="sensor mount and look angle, +- deg", ylabel="success %", title="success")
    ax_s.legend(fontsize=7, loc="lower right")
    for ax in (ax_c, ax_s):
        ax.set_xticks(list(s.angles_deg))
        ax.grid(alpha=0.3)
    fig.suptitle(command, fontsize=7)
    return png_bytes(plt, fig, rect=(0, 0, 1, 0.95))


def target(rows: list[list], gid: str, variant: str, tol: float) -> tuple[bool, str]:
    """Issue 14's target at the recommended geometry, on the test layouts."""
    bv = next(r for r in rows if r[0] == gid and r[3] == BV_TUNED)
    q = next(r for r in rows if r[0] == gid and r[3] == variant)
    checks = [("fewer contacts than the re-tuned BV", q[8] < bv[8]), ("Welch p < 0.05", q[13] < 0.05),
              ("success >= 95 %", q[5] >= 0.95), (f"success at most {tol:g} point below the BV's",
                                                  100 * (bv[5] - q[5]) <= tol + 1e-9)]
    met = all(ok for _, ok in checks)
    text = "; ".join(f"{name}: {'yes' if ok else 'NO'}" for name, ok in checks)
    return met, (f"{variant} {100 * q[5]:.1f} % / {q[8]:.3f} contacts vs re-tuned BV {100 * bv[5]:.1f} % / "
                 f"{bv[8]:.3f} (t = {q[12]:.2f}, p = {format_p(q[13])}): {text}")


def markdown(s: Study, rows, rec, target_line: str, met: bool, command: str) -> str:
    lines = [f"# Sensing-geometry study\n\n`{command}`\n",
             f"Per geometry: the classical BV's {len(s.gains.points())} gain sets and {len(s.seeds)} training "
             f"seed(s) of {', '.join(s.variants)} ({s.episodes} episodes each) ranked on {s.validation_trials} "
             f"validation layouts (eval seed {s.validation_seed}); the chosen ones on {s.trials} unseen test "
             f"layouts (eval seed {s.eval_seed})"
             + (f"; the geometry recommended on validation on all {s.trials}, the others on the first "
                f"{s.screen_trials} (a screen)" if s.screen_trials else "")
             + ". Welch t and p on contacts per episode against that geometry's re-tuned BV.\n",
             "| geometry | controller | n | success % [95% CI] | contacts/ep [95% CI] | time s | Welch p | chosen |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r[1]} +-{r[2]:g} | {r[3]} | {r[4]} | {100 * r[5]:.1f} [{100 * r[6]:.1f}, {100 * r[7]:.1f}] | "
                     f"{r[8]:.3f} [{r[9]:.3f}, {r[10]:.3f}] | {r[11]:.2f} | {format_p(r[13])} | {r[14]} |")
    lines += ["", f"**Recommended (on validation numbers): {rec[0]} with {rec[1]}.** On the test layouts: "
              f"{target_line}.", "", f"Target {'met' if met else 'not met'}.", "",
              "Files: summary.csv (this table), gains.csv and tables.csv (every validation candidate, the chosen "
              "ones marked), trials.csv (every test trial), fig_geometry.png, policies/ (each chosen table)."]
    return "\n".join(lines) + "\n"


def write(s: Study, geos: list[Geometry], st: Stage1, ch: Chosen, test: dict, results: dict, texts: dict,
          rec: tuple[str, str], out: Path, command: str) -> None:
    rows = summary(s, geos, ch, test, results)
    gains, tables = validation_rows(s, geos, ch)
    met, line = target(rows, rec[0], rec[1], s.tolerance_pct)
    files: dict[Path, str | bytes] = {
        out / "summary.csv": csv_text(rows, SUMMARY_HEADER),
        out / "gains.csv": csv_text(gains, ["geometry", *s.gains.points()[0], "val_success", "val_contacts", "chosen"]),
        out / "tables.csv": csv_text(tables, ["geometry", "variant", "seed", "val_success", "val_contacts", "chosen"]),
        out / "trials.csv": csv_text(trial_rows(s, geos, test, results),
                                 ["geometry", "arm", "trial", "layout_seed", "success", "collisions", "time_s"]),
        out / "fig_geometry.png": figure(s, rows, command),
        out / "report.md": markdown(s, rows, rec, line, met, command),
    }
    for g in geos:
        for v in s.variants:
            files[out / "policies" / f"{g.gid}-{v}.json"] = texts[st.pids[g.gid, v, s.seeds[ch.tables[g.gid, v].index]]]
    atomic.write_all(files)
