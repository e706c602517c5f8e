"""Validation of the MPS core: still water and the Martin & Moyce dam break, with plots for docs/.

    python validation/core.py [--device cpu|cuda] [--quick]

Writes docs/img/hydrostatic_profile.png, docs/img/dam_break_front.png and prints the tables that
docs/validation.md quotes (with the device named). --quick runs the shipped cases only (no finer spacing).
"""

from __future__ import annotations

import argparse
import os
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import warp as wp  # noqa: E402

import mps_warp  # noqa: E402,F401
from mps_warp.analysis.validation import compare_front, dam_break_front, hydrostatic_check, martin_moyce  # noqa: E402
from mps_warp.case import load_case  # noqa: E402
from mps_warp.physics.solver import Solver  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = os.path.join(ROOT, "cases")
IMG = os.path.join(ROOT, "docs", "img")


def hydrostatic(device, end):
    case = load_case(os.path.join(CASES, "hydrostatic.toml"), [f"time.end={end}"])
    t0 = time.perf_counter()
    r = hydrostatic_check(Solver(case, device), window_start=end / 2)
    wall = time.perf_counter() - t0
    l0 = case.spacing
    print(f"hydrostatic ({device}, l0 = {l0} m, {end} s, averaged over [{end / 2}, {end}] s, {wall:.0f} s wall):")
    print(f"  bottom-wall pressure error {100 * r['bottom_wall_error']:+.2f} %; bottom fluid row {100 * r['bottom_error']:+.2f} %; top-row drift {r['top_row_drift'] / l0:+.2f} l0;"
          f" mean-height drift {r['mean_height_drift'] / l0:+.3f} l0; max |v| (2nd half) {r['max_velocity']:.3f} m/s;"
          f" final RMS |v| {r['rms_velocity']:.4f} m/s")
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.plot(r["profile_exact"] / 1000, r["profile_y"], "k-", label=r"$\rho g (h - y)$")
    ax.plot(r["profile_p"] / 1000, r["profile_y"], "o", ms=3, label="mps-warp, row means")
    ax.set_xlabel("pressure [kPa]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"still water, l0 = {l0} m, {device}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(IMG, "hydrostatic_profile.png"), dpi=110)
    plt.close(fig)
    return r


def dam_break(device, spacings):
    fig, ax = plt.subplots(figsize=(6, 4.5))
    mm = martin_moyce("front")
    ax.plot(mm[:, 0], mm[:, 1], "ks", label="Martin & Moyce (1952)")
    print(f"dam break ({device}): front against Martin & Moyce, T <= 2.5")
    print("| spacing | particles | steps | wall [s] | max error | front speed dZ/dT (M&M 1.227) | time shift | "
          "max error after shift |")
    print("|---|---|---|---|---|---|---|---|")
    for l0 in spacings:
        case = load_case(os.path.join(CASES, "dam_break.toml"), [f"particles.spacing={l0}", f"time.dt={l0 / 10}"])
        s = Solver(case, device)
        t0 = time.perf_counter()
        front = dam_break_front(s, T_end=3.4)
        wall = time.perf_counter() - t0
        c = compare_front(front, 2.5)
        print(f"| a/{round(0.1 / l0)} | {s.particles.count:,} | {s.step_count} | {wall:.0f} | "
              f"{100 * np.abs(c['relative_error']).max():.1f} % | {c['speed_sim']:.3f} | {c['time_shift']:+.2f} | "
              f"{100 * np.abs(c['aligned_error']).max():.1f} % |")
        ax.plot(front[:, 0], front[:, 1], "-", label=f"mps-warp, l0 = a/{round(0.1 / l0)}")
    ax.set_xlabel(r"$T = t \sqrt{2g/a}$")
    ax.set_ylabel(r"$Z = x_{front}/a$")
    ax.set_xlim(0, 3.4)
    ax.legend()
    ax.set_title(f"dam-break surge front ({device})")
    fig.tight_layout()
    fig.savefig(os.path.join(IMG, "dam_break_front.png"), dpi=110)
    plt.close(fig)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--device", default="cpu")
    p.add_argument("--quick", action="store_true")
    args = p.parse_args()
    device = wp.get_device(args.device)
    os.makedirs(IMG, exist_ok=True)
    hydrostatic(device, 1.0 if args.quick else 2.0)
    dam_break(device, [0.005] if args.quick else [0.005, 0.0025])


if __name__ == "__main__":
    main()
