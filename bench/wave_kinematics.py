"""Where a progressive wave's dispersion goes wrong: the velocity and dynamic pressure under the wave against the
surface elevation, depth by depth (bench/dispersion.toml, 0.4-2.3 m from the paddle).

    python bench/wave_kinematics.py [--device cpu] [--spacing 0.02] [--start 4.0] [--set KEY=VALUE ...]

Nine snapshots 0.1 s apart from --start (one period and a bit). In each, the first harmonic along x at the
simulated wavenumber (--k, default the fit of bench/dispersion.toml at l0 = 0.02 m) of: the surface elevation
eta (the highest particle of each l0-wide column plus l0/2), the horizontal and vertical velocity u, v of the
fluid in depth bins, of the free-surface particles alone, and the dynamic pressure P - rho g (h - y) of the
interior particles. Each is divided by omega |eta| (velocities) or rho g |eta| (pressure) and averaged over the
snapshots. Linear theory for a wave of wavenumber k in deep water: |u| = |v| = omega |eta| e^{-k d} and
|p_dyn| = rho g |eta| e^{-k d}, with omega^2 = g k. A simulated field that decays as e^{-k_sim d} with the
amplitudes of theory is a consistent potential flow of the wrong wavenumber; which of the three is off at the
surface says which condition the discretisation breaks.
"""

from __future__ import annotations

import argparse
import math
import os

import numpy as np

from mps_warp.case import load_case
from mps_warp.scene.particles import FLUID
from mps_warp.physics.solver import Solver

HERE = os.path.dirname(os.path.abspath(__file__))
BINS = np.array([0.0, 0.04, 0.08, 0.12, 0.16, 0.2, 0.25, 0.3, 0.4])  # depth below the still level [m]


def first_harmonic(k: float, x: np.ndarray, y: np.ndarray) -> complex:
    basis = np.stack([np.cos(k * x), np.sin(k * x), np.ones_like(x)], axis=1)
    a = np.linalg.lstsq(basis, y, rcond=None)[0]
    return complex(a[0], a[1])


def snapshot(state, spacing: float, depth: float, k: float, omega: float, rho: float, g: float, x0=0.4, x1=2.3):
    fluid = (state["kind"] == FLUID) & (state["x"][:, 0] > x0) & (state["x"][:, 0] < x1)
    X, Y = state["x"][fluid, 0], state["x"][fluid, 1]
    U, V, P, S = state["v"][fluid, 0], state["v"][fluid, 1], state["p"][fluid], state["surface"][fluid]
    columns = np.arange(x0, x1 - 1e-9, spacing)
    top = np.array([Y[(X >= c) & (X < c + spacing)].max() for c in columns]) + 0.5 * spacing - depth
    eta = first_harmonic(k, columns + 0.5 * spacing, top)
    rows = []
    for a, b in zip(BINS[:-1], BINS[1:]):
        m = (depth - Y >= a) & (depth - Y < b)
        inner = m & (S == 0)
        rows.append((first_harmonic(k, X[m], U[m]) / (omega * eta), first_harmonic(k, X[m], V[m]) / (omega * eta),
                     first_harmonic(k, X[inner], P[inner] - rho * g * (depth - Y[inner])) / (rho * g * eta)))
    s = S == 1
    surface = (first_harmonic(k, X[s], U[s]) / (omega * eta), first_harmonic(k, X[s], V[s]) / (omega * eta))
    return abs(eta), np.array(rows), np.array(surface)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--device", default="cpu")
    p.add_argument("--spacing", type=float, default=0.02)
    p.add_argument("--start", type=float, default=4.0)
    p.add_argument("--k", type=float, default=5.29, help="wavenumber of the harmonic fits [1/m]")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    a = p.parse_args(argv)
    dt = 0.02 * math.sqrt(a.spacing / 9.81)
    case = load_case(os.path.join(HERE, "dispersion.toml"),
                     [f"particles.spacing={a.spacing}", f"time.dt={dt}", "output.vtk=false"] + a.set)
    rho, g, depth = case.physics.density, math.hypot(*case.physics.gravity), 0.9
    omega = 2 * math.pi / case.wavemaker.period
    s = Solver(case, a.device)
    times = [a.start + 0.1 * i for i in range(9)]
    results = []
    while times:
        s.step()
        if s.time >= times[0] - 0.5 * s.dt:
            results.append(snapshot(s.state.to_numpy(), a.spacing, depth, a.k, omega, rho, g))
            times.pop(0)
    rows = np.array([r[1] for r in results])
    surface = np.array([r[2] for r in results])
    print(f"bench/dispersion.toml at l0 = {a.spacing} m {' '.join(a.set)}; |eta| = "
          f"{1000 * np.mean([r[0] for r in results]):.2f} mm; fits at k = {a.k} 1/m (linear theory 6.288)")
    print("| depth [m] | e^{-k d} | abs(u) / (omega abs(eta)) | abs(v) / (omega abs(eta)) | abs(p_dyn) / (rho g abs(eta)) |")
    print("|---|---|---|---|---|")
    for j, (lo, hi) in enumerate(zip(BINS[:-1], BINS[1:])):
        d = 0.5 * (lo + hi)
        u, v, pd = (np.abs(rows[:, j, c]).mean() for c in range(3))
        print(f"| {lo:.2f}-{hi:.2f} | {math.exp(-a.k * d):.3f} | {u:.3f} | {v:.3f} | {pd:.3f} |")
    print(f"| surface particles | 1 | {np.abs(surface[:, 0]).mean():.3f} | {np.abs(surface[:, 1]).mean():.3f} | 0 (imposed) |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
