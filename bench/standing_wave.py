"""A linear standing wave in a closed tank: its period against linear theory, the dispersion check without a
wavemaker, a beach or gauge windows.

    python bench/standing_wave.py [--device cpu] [--length 1.0] [--spacing 0.02] [--periods 3] [--set KEY=VALUE ...]

The tank is L long with water h = L / 2 deep; the mode eta = a sin(omega t) cos(k x), k = 2 pi / L (its slope
vanishes at both walls), a = 0.0145 L (k a = 0.091, the wave tank's steepness). With L = 1 m it is the wave tank's
wave (k = 6.28 1/m, deep water, T = 0.8003 s from omega^2 = g k tanh(k h)). The water starts flat with the mode's
velocity at its peak (potential flow):
    u = -a omega cosh(k y) / sinh(k h) sin(k x),   v = a omega sinh(k y) / sinh(k h) cos(k x)   (y from the bottom)
Two gauges 0.1 L from each wall read the surface; their mean is fitted by a damped sinusoid, e^{-d t} (A sin w t +
B cos w t) + c, over the periods run; the mean zero up-crossing period is printed beside it. Columns: L, l0,
overrides, particles, fitted period, crossing period, theory, error of the fitted omega, fitted amplitude / a at the
gauges, damping d [1/s], level c [mm], wall time. At a fixed frequency a relative error e in omega is an error of about -2 e in
the wavenumber (deep water, omega^2 ~ g k): a wave 1 / (1 + e)^2 times as long.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np
from scipy.optimize import curve_fit

from mps_warp.case import parse_case
from mps_warp.geometry import FLUID
from mps_warp.report import zero_upcrossings
from mps_warp.solver import Solver

G = 9.81

CASE = """
[case]
name = "standing_wave"
description = "Linear standing wave, L = {length} m, h = {depth} m"
[physics]
gravity = [0.0, -9.81]
density = 1000.0
viscosity = 1.01e-6
[particles]
spacing = {spacing}
[mps]
gradient = "symmetric"
re_density = 3.1
re_laplacian = 3.1
[time]
end = {end}
dt = {dt}
velocity_scale = 0.5
[tank]
width = {length}
height = {height}
[[fluid]]
x = [0.0, {length}]
y = [0.0, {depth}]
[[gauge]]
x = {left}
name = "left"
[[gauge]]
x = {right}
name = "right"
[output]
vtk = false
"""


def theory(length: float) -> tuple[float, float]:
    k = 2 * math.pi / length
    return k, math.sqrt(G * k * math.tanh(k * 0.5 * length))


def run(length: float, spacing: float, periods: float, device: str, overrides: list[str], save: str = "") -> dict:
    k, omega = theory(length)
    depth, amplitude = 0.5 * length, 0.0145 * length
    end = periods * 2 * math.pi / omega
    dt = 0.02 * math.sqrt(spacing / G)  # dt sqrt(g / l0) = 0.02, as the paper's cases
    text = CASE.format(spacing=spacing, end=end, dt=dt, length=length, depth=depth, height=0.8 * length,
                       left=0.1 * length, right=0.9 * length)
    case = parse_case(text, overrides, name="standing_wave")
    s = Solver(case, device)
    fluid = s.particles.kind == FLUID
    x = s.state.x.numpy()
    v = np.zeros_like(x)
    X, Y = x[fluid, 0], x[fluid, 1]
    v[fluid, 0] = -amplitude * omega * np.cosh(k * Y) / math.sinh(k * depth) * np.sin(k * X)
    v[fluid, 1] = amplitude * omega * np.sinh(k * Y) / math.sinh(k * depth) * np.cos(k * X)
    s.state.v.assign(v)
    t, eta = [], []
    start = time.perf_counter()
    while s.time < end - 1e-9:
        info = s.step()
        t.append(info.time)
        eta.append(0.5 * (info.gauges[0] + info.gauges[1]))
    wall = time.perf_counter() - start
    t, eta = np.array(t), np.array(eta, dtype=float)
    ok = np.isfinite(eta)
    model = lambda t, a, b, w, d, c: np.exp(-d * t) * (a * np.sin(w * t) + b * np.cos(w * t)) + c  # noqa: E731
    scale = amplitude * math.cos(k * 0.1 * length)
    (a, b, w, d, c), _ = curve_fit(model, t[ok], eta[ok], p0=(scale, 0.0, omega, 0.0, 0.0))
    up = zero_upcrossings(t[ok], eta[ok] - c)
    if save:
        np.savez(save, t=t, eta=eta)
    return {"crossing_period": float(np.mean(np.diff(up))) if len(up) > 1 else float("nan"), "spacing": spacing, "particles": s.particles.count, "steps": len(t), "wall": wall,
            "omega": w, "omega_theory": omega, "error": w / omega - 1, "amplitude": math.hypot(a, b) / scale,
            "damping": d, "level": c, "overrides": overrides}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--device", default="cpu")
    p.add_argument("--length", type=float, default=1.0)
    p.add_argument("--spacing", type=float, default=0.02)
    p.add_argument("--periods", type=float, default=3.0)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--save", default="", help="write the gauge series (t, eta) to this .npz file")
    a = p.parse_args(argv)
    r = run(a.length, a.spacing, a.periods, a.device, a.set, a.save)
    print(f"| {a.length} | {r['spacing']} | {' '.join(r['overrides']) or 'as shipped'} | {r['particles']} | "
          f"{2 * math.pi / r['omega']:.4f} | {r['crossing_period']:.4f} | {2 * math.pi / r['omega_theory']:.4f} | "
          f"{100 * r['error']:+.2f} % | "
          f"{r['amplitude']:.3f} | {r['damping']:.3f} | {1000 * r['level']:+.2f} | {r['wall']:.0f} s on {a.device} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
