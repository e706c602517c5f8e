"""The dispersion measurement's figure: each gauge's first-harmonic phase lag behind the complete linear solution
and its first-harmonic height over that solution's, against x, for the runs of bench/dispersion.toml kept under
docs/data (decimated gauge series, named dispersion_l0_<l0>_[<scheme>_]<card>_gauges.npz), with the fitted
wavenumbers.

    python bench/dispersion_plot.py [--png docs/img/dispersion_phase.png]

A wave with the right wavenumber has a lag that does not grow with x; a slope s [rad/m] means k_sim = k + s.
"""

from __future__ import annotations

import argparse
import glob
import os
import re

import numpy as np

from mps_warp.case import parse_case
from mps_warp.analysis.report import analyse_gauge, complete_linear, fitted_wavenumber, steady_window
from mps_warp.physics.wavemaker import regular_wave

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "..", "docs", "data")


def analyse(path: str):
    d = np.load(path)
    text = d["case"].item()
    # the spacing was an override: the analysis does not need it
    case = parse_case(text.decode() if isinstance(text, bytes) else str(text), [], name="dispersion")
    m = re.search(r"l0_([0-9.]+)_(.*)_gauges", os.path.basename(path))
    spacing, tag = float(m.group(1)), m.group(2)  # tag: [scheme_]card, e.g. "h100" (as shipped) or "g5_h200"
    wave = regular_wave(case)
    t, xs, eta = d["time"].astype(float), d["x"], d["eta"].astype(float)
    linear = complete_linear(wave, xs, t)
    reports = []
    for x, e, lin in zip(xs, eta, linear):
        window = steady_window(case, wave, float(x), t[-1])
        if window[1] - window[0] >= wave.period:
            reports.append(analyse_gauge(t, e, float(x), wave, window, f"x{x:.2f}", lin))
    scheme, card = tag.rsplit("_", 1) if "_" in tag else ("", tag)
    label = f"l0 = {spacing} m, {SCHEMES.get(scheme, scheme)}, {card.upper()}"
    return spacing, wave, reports, label


SCHEMES = {"": "eq. (5), one radius 3.1 l0", "g5": "eq. (5), re_gradient 5.0 l0", "cs25": "capped 2.5 l0 + shifting",
           "diffs": "difference + shifting (shipped), 10 s"}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--png", default=os.path.join(HERE, "..", "docs", "img", "dispersion_phase.png"))
    a = p.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.2))
    print("| run | gauges | k fitted [1/m] (theory 6.288) | against the complete linear solution "
          "| H1 / H1 linear at 1 m |")
    print("|---|---|---|---|---|")
    runs = sorted((analyse(path) for path in glob.glob(os.path.join(DATA, "dispersion_l0_*_gauges.npz"))),
                  key=lambda run: (-run[0], run[3]))  # coarsest first
    for spacing, wave, reports, label in runs:
        k_steady = fitted_wavenumber(reports, wave)
        k_linear = fitted_wavenumber(reports, wave, "phase_lag_linear")
        at1 = [r for r in reports if abs(r.x - 1.0) < 1e-6]
        ratio = at1[0].harmonic_height / at1[0].harmonic_height_linear if at1 else float("nan")
        print(f"| {label} | {len(reports)} | {k_steady:.3f} ({100 * (k_steady / wave.k - 1):+.1f} %) | "
              f"{k_linear:.3f} ({100 * (k_linear / wave.k - 1):+.1f} %) | {ratio:.3f} |")
        x = np.array([r.x for r in reports])
        lag = np.degrees(np.unwrap(np.radians([r.phase_lag_linear for r in reports])))
        ax.plot(x, lag, "o-", label=f"{label}: k = {k_linear:.2f} 1/m")
        bx.plot(x, [r.harmonic_height / r.harmonic_height_linear for r in reports], "o-", label=label)
    ax.axhline(0.0, color="k", lw=0.8, label=f"linear theory, k = {runs[0][1].k:.2f} 1/m")
    ax.set_xlabel("gauge x [m]")
    ax.set_ylabel("phase lag behind linear theory [deg]")
    ax.set_title("bench/dispersion.toml: phase")
    ax.legend(fontsize=7)
    bx.axhline(1.0, color="k", lw=0.8)
    bx.set_xlabel("gauge x [m]")
    bx.set_ylabel("H1 / H1 of the complete linear solution")
    bx.set_title("first-harmonic height (near field included)")
    bx.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(a.png, dpi=100)
    print(f"plot: {a.png}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
