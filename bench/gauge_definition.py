"""How much of the wave tank's height error is the gauge's own definition (issue 24, item 1).

    python bench/gauge_definition.py [--case cases/wave_tank_coarse.toml] [--gauges 1.0,1.25] [--from 3.2]
                                     [--every 2] [--set KEY=VALUE ...]

One run, sampled every `--every` steps; at each gauge the surface elevation read several ways from the same
particles:
  - shipped: physics/gauges.py's (the highest fluid particle within GAUGE_HALF_WIDTH = 1 l0 of the gauge whose
    number density is at least GAUGE_MIN_DENSITY = 0.5 n0, plus l0 / 2),
  - the same with other half-widths and density floors (0 = no floor),
  - interpolated: the top particle of each l0-wide column on both sides of the gauge, linearly interpolated to
    the gauge's x (no density floor).
For each, the first harmonic H1 over the whole periods from --from to the end against linear theory's H. The
same window the report uses at 1 m for the coarse case (3.2-4.8 s).
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

import mps_warp as mw
from mps_warp.analysis.signals import harmonic
from mps_warp.physics.wavemaker import regular_wave
from mps_warp.scene.particles import FLUID

ROOT = Path(__file__).resolve().parents[1]
VARIANTS = [(1.0, 0.5), (1.0, 0.0), (0.5, 0.5), (0.5, 0.0), (1.0, 0.3), (1.5, 0.5)]  # (half-width l0, floor n0)


def top(xs, keep, xg, half):
    band = keep & (np.abs(xs[:, 0] - xg) < half)
    return float(xs[band, 1].max()) if band.any() else math.nan


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--case", default=str(ROOT / "cases" / "wave_tank_coarse.toml"))
    p.add_argument("--device", default="cpu")
    p.add_argument("--gauges", default="1.0,1.25")
    p.add_argument("--from", dest="start", type=float, default=3.2)
    p.add_argument("--every", type=int, default=2)
    p.add_argument("--set", dest="overrides", action="append", default=[])
    args = p.parse_args()
    gauges = [float(v) for v in args.gauges.split(",")]

    case = mw.load_case(args.case, ["output.vtk=false", *args.overrides])
    sim = mw.Simulation(case, device=args.device)
    solver = sim.solver
    wave = regular_wave(case)
    l0, h = case.spacing, wave.depth
    n0 = solver.lattice.n0
    fluid = solver.state.kind.numpy() == FLUID
    samples = {(g, v): [] for g in gauges for v in VARIANTS + ["interpolated"]}
    times = []
    started = time.perf_counter()
    for t in sim.samples(args.every):
        xs, n = solver.state.x.numpy(), solver.state.n.numpy()
        times.append(t)
        for g in gauges:
            for half, floor in VARIANTS:
                samples[(g, (half, floor))].append(top(xs, fluid & (n >= floor * n0), g, half * l0) + 0.5 * l0 - h)
            left = top(xs, fluid, g - 0.5 * l0, 0.5 * l0)
            right = top(xs, fluid, g + 0.5 * l0, 0.5 * l0)
            samples[(g, "interpolated")].append(0.5 * (left + right) + 0.5 * l0 - h)
    t = np.array(times)
    periods = math.floor((t[-1] - args.start) / wave.period + 1e-9)
    window = t >= t[-1] - periods * wave.period - 1e-9
    print(f"{case.case.name}: l0 = {l0} m, H = {wave.height} m, T = {wave.period} s; {len(t):,} samples in "
          f"{time.perf_counter() - started:.0f} s; window {t[window][0]:.3f}-{t[window][-1]:.3f} s ({periods} periods)")
    print("| gauge | reading | H1 [mm] | against linear theory | mean level [l0] |")
    print("|---|---|---|---|---|")
    for g in gauges:
        for v in VARIANTS + ["interpolated"]:
            eta = np.array(samples[(g, v)])
            ok = window & np.isfinite(eta)
            h1 = 2 * abs(harmonic(t[ok], eta[ok], wave.omega))
            name = ("shipped: " if v == VARIANTS[0] else "") + (
                f"half-width {v[0]:g} l0, floor {v[1]:g} n0" if v != "interpolated" else
                "two columns interpolated, no floor")
            print(f"| {g:g} m | {name} | {1000 * h1:.2f} | {100 * (h1 / wave.height - 1):+.1f} % | "
                  f"{np.mean(eta[ok]) / l0:+.2f} |")


if __name__ == "__main__":
    main()
