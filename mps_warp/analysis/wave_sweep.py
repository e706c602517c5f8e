"""A sweep over wave periods in a wave tank (no body), against linear theory. At every gauge in the sweep's range
([report] gauges_from, gauges_to; all gauges without them): the incident wave's first-harmonic height, separated
from the beach's reflection with the gauge's two neighbours once the incident wave is steady at every gauge
(report.local_incident), the single gauge's first-harmonic height in its window before the reflection returns where
it has one, and the up-crossing period from the wave's arrival to the end (report.arrived_period). Per member: the
incident wave's height and wavenumber from all the gauges, and the beach's reflection coefficient once the
reflected wave is steady too (report.separate_gauges). The goals (issue 24) are judged on the incident heights and
the periods.

The figures come from each member's results.h5, not from sweep.csv, so that a sweep run before a figure existed
is reported in full. Writes FOLDER/wave_periods.csv (a row per member and gauge, then the array's row with gauge
"incident") and FOLDER/wave_periods.png."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from ..io.results import read_results
from ..physics.wavemaker import regular_wave
from .report import analyse_gauge, arrived_period, local_incident, separate_gauges, steady_window

HEIGHT_GOAL = 0.03  # issue 24: height within 3 % of linear theory
PERIOD_GOAL = 0.02  # and period within 2 %


def member_figures(folder: Path, x_range: tuple[float, float]) -> dict:
    """{"period", "height", "k", "gauges": [{name, x, incident_over_H, H1_over_H, T_over_T}], "incident" and
    "reflection": report.Separation or None}."""
    r = read_results(folder)
    case, t = r.case, r.gauge_time
    wave = regular_wave(case)
    inside = {n: g for n, g in r.gauges.items() if x_range[0] - 1e-9 <= g[0] <= x_range[1] + 1e-9}
    incident = separate_gauges(case, wave, t, inside, steady_reflection=False)
    local = local_incident(t, inside, wave, incident.window, incident.k) if incident and len(inside) >= 3 else {}
    gauges = []
    for name, (x, eta) in sorted(inside.items(), key=lambda item: item[1][0]):
        window = steady_window(case, wave, x, t[-1])
        h1 = math.nan
        if window[1] - window[0] >= wave.period:
            h1 = analyse_gauge(t, eta, x, wave, window, name).harmonic_height / wave.height
        gauges.append({"name": name, "x": float(x), "incident_over_H": local.get(name, math.nan) / wave.height,
                       "H1_over_H": h1, "T_over_T": arrived_period(t, eta, wave, window[0]) / wave.period})
    return {"period": wave.period, "height": wave.height, "k": wave.k, "gauges": gauges, "incident": incident,
            "reflection": separate_gauges(case, wave, t, inside, steady_reflection=True)}


def wave_sweep_report(folder: Path, manifest: dict, rows: list[dict], report: dict, png: Path | None,
                      log=print) -> dict:
    """The table, the goals' verdict, the CSV and the plot; {"members": [member_figures ...]}."""
    x_range = (float(report.get("gauges_from", -math.inf)), float(report.get("gauges_to", math.inf)))
    members = []
    for row in rows:
        if row["status"] != "complete":
            continue
        members.append(member_figures(folder / row["folder"], x_range))
    members.sort(key=lambda m: m["period"])
    if not members:
        log("  no complete member: no wave figures")
        return {"members": []}
    log("  waves against linear theory, at each gauge: the incident wave's first-harmonic height over H (separated "
        "from the reflection with the two neighbours), in brackets the gauge's own before the reflection returns, "
        "and the up-crossing period over T")
    worst_h = worst_t = 0.0
    for m in members:
        cells = []
        for g in m["gauges"]:
            inc, h, p = g["incident_over_H"], g["H1_over_H"], g["T_over_T"]
            cells.append(f"{g['name']} " + (f"H {100 * (inc - 1):+.1f} %" if np.isfinite(inc) else "H -")
                         + (f" ({100 * (h - 1):+.1f})" if np.isfinite(h) else "")
                         + (f" T {100 * (p - 1):+.2f} %" if np.isfinite(p) else " T -"))
            if np.isfinite(inc):
                worst_h = max(worst_h, abs(inc - 1))
            if np.isfinite(p):
                worst_t = max(worst_t, abs(p - 1))
        s, rf = m["incident"], m["reflection"]
        line = (f"; all gauges: incident H1 {100 * (s.incident_height / m['height'] - 1):+.1f} %, k "
                f"{100 * (s.k / m['k'] - 1):+.1f} % (residual {s.residual:.3f})" if s is not None
                else "; the incident wave is not steady at every gauge for two periods")
        line += (f", reflection {rf.reflection:.3f}" if rf is not None else ", reflection: the run ends before the "
                 "reflected wave is steady")
        log(f"    T = {m['period']:.2f} s, H = {1000 * m['height']:.1f} mm: " + ", ".join(cells) + line)
    log(f"  largest incident-height error at a gauge {100 * worst_h:.1f} % (goal {100 * HEIGHT_GOAL:.0f} %: "
        f"{'met' if worst_h <= HEIGHT_GOAL else 'NOT met'}), largest period error {100 * worst_t:.2f} % (goal "
        f"{100 * PERIOD_GOAL:.0f} %: {'met' if worst_t <= PERIOD_GOAL else 'NOT met'})")
    _write_csv(folder / "wave_periods.csv", members)
    log(f"  table: {folder / 'wave_periods.csv'}")
    path = Path(png) if png else folder / "wave_periods.png"
    _plot(path, members, manifest.get("name", ""))
    log(f"  plot: {path}")
    return {"members": members, "worst_height_error": worst_h, "worst_period_error": worst_t}


def _write_csv(path: Path, members: list[dict]) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["period_s", "height_m", "gauge", "x_m", "incident_over_H", "H1_over_H", "T_over_T", "k_over_k",
                    "reflection"])
        for m in members:
            for g in m["gauges"]:
                w.writerow([m["period"], m["height"], g["name"], g["x"], f"{g['incident_over_H']:.5f}",
                            f"{g['H1_over_H']:.5f}", f"{g['T_over_T']:.5f}", "", ""])
            s, rf = m["incident"], m["reflection"]
            w.writerow([m["period"], m["height"], "all", "",
                        f"{s.incident_height / m['height']:.5f}" if s else "nan", "", "",
                        f"{s.k / m['k']:.5f}" if s else "nan", f"{rf.reflection:.5f}" if rf else "nan"])


def _plot(path: Path, members: list[dict], title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(7.5, 8.4), sharex=True)
    names = [g["name"] for g in members[0]["gauges"]]
    periods = np.array([m["period"] for m in members])
    cmap = plt.get_cmap("viridis")
    for j, name in enumerate(names):
        color = cmap(j / max(len(names) - 1, 1))
        for ax, key in ((axes[0], "incident_over_H"), (axes[1], "T_over_T")):
            v = [next((g[key] for g in m["gauges"] if g["name"] == name), math.nan) for m in members]
            ax.plot(periods, 100 * (np.array(v) - 1), "o-", color=color, ms=4, lw=1, label=name)
    inc = [m for m in members if m["incident"] is not None]
    if inc:
        axes[0].plot([m["period"] for m in inc], [100 * (m["incident"].incident_height / m["height"] - 1)
                                                  for m in inc], "ks--", lw=1.5, ms=6, label="all gauges")
    ref = [m for m in members if m["reflection"] is not None]
    if ref:
        axes[2].plot([m["period"] for m in ref], [m["reflection"].reflection for m in ref], "ks-")
    for ax, goal in ((axes[0], 100 * HEIGHT_GOAL), (axes[1], 100 * PERIOD_GOAL)):
        ax.axhspan(-goal, goal, color="tab:green", alpha=0.12, zorder=0)
        ax.axhline(0, color="0.4", lw=0.8)
    axes[0].set_ylabel("incident H1 / H - 1 [%]")
    axes[1].set_ylabel("T / T_paddle - 1 [%]")
    axes[2].set_ylabel("beach reflection K_r")
    axes[2].set_xlabel("wave period T [s]")
    axes[0].legend(fontsize=7, ncol=4)
    axes[0].set_title(f"{title}: waves against linear theory (green: issue 24's goal)", fontsize=9)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
