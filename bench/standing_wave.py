"""A linear standing wave in a closed tank: its period against linear theory, the dispersion check without a
wavemaker, a beach or gauge windows.

    python bench/standing_wave.py [--device cpu] [--length 1.0] [--waves 1] [--spacing 0.02] [--periods 3]
                                  [--set KEY=VALUE ...]

The tank is L long (`--waves m`: m L) with water h = L / 2 deep; the mode eta = a sin(omega t) cos(k x), k = 2 pi / L
(its slope vanishes at both walls), a = 0.0145 L (k a = 0.091, the wave tank's steepness). With L = 1 m it is the
wave tank's wave (k = 6.28 1/m, deep water, T = 0.8003 s from omega^2 = g k tanh(k h)). The water starts flat with
the mode's velocity at its peak (potential flow; with `--settle S`, after S seconds at rest, added to what the
particles then have):
    u = -a omega cosh(k y) / sinh(k h) sin(k x),   v = a omega sinh(k y) / sinh(k h) cos(k x)   (y from the bottom)
Two gauges 0.1 L from each wall read the surface; their mean is fitted by a damped sinusoid, e^{-d t} (A sin w t +
B cos w t) + c, over the periods run; the mean zero up-crossing period is printed beside it. The whole fluid's
velocity projected on the mode's (sum v . phi / sum phi . phi, a omega cos(omega t) in theory) is fitted by a damped
sinusoid as well: far less noisy than two gauges. Columns: L, l0, overrides, particles, fitted period, crossing
period, theory, error of the fitted omega, fitted amplitude / a at the gauges, damping d [1/s], level c [mm], then
the modal fit's omega error, amplitude / (a omega) and damping [1/s], wall time. At a fixed frequency a relative
error e in omega is an error of about -2 e in the wavenumber (deep water, omega^2 ~ g k): a wave 1 / (1 + e)^2 times
as long.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np
from scipy.optimize import curve_fit

from mps_warp.case import parse_case
from mps_warp.scene.particles import FLUID
from mps_warp.analysis.report import zero_upcrossings
from mps_warp.physics.solver import Solver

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


def theory(length: float, depth_ratio: float = 0.5) -> tuple[float, float]:
    k = 2 * math.pi / length
    return k, math.sqrt(G * k * math.tanh(k * depth_ratio * length))


def make_solver(length: float, spacing: float, periods: float, device: str, overrides: list[str], waves: int = 1,
                settle: float = 0.0, depth_ratio: float = 0.5, stream=None):
    """The closed tank, `waves` wavelengths long and water depth_ratio L deep, with the mode's velocity at its peak
    (after `settle` seconds at rest, added to the settled particles' velocities at their positions): (solver, end
    time, k, omega, amplitude). `stream`: the solver's own CUDA stream (several tanks on one GPU)."""
    k, omega = theory(length, depth_ratio)
    depth, amplitude = depth_ratio * length, 0.0145 * length
    end = settle + periods * 2 * math.pi / omega
    dt = 0.02 * math.sqrt(spacing / G)  # dt sqrt(g / l0) = 0.02, as the paper's cases
    text = CASE.format(spacing=spacing, end=end, dt=dt, length=waves * length, depth=depth,
                       height=spacing * math.ceil((depth + 0.3 * length) / spacing - 1e-6),
                       left=0.1 * length, right=(waves - 0.1) * length)
    case = parse_case(text, overrides, name="standing_wave")
    s = Solver(case, device, stream=stream)
    while s.time < settle - 1e-9:
        s.step()
    fluid = s.state.kind.numpy() == FLUID  # after the settling: the memory order changes (particles.reorder_every)
    x, v = s.state.x.numpy(), s.state.v.numpy()
    phi_x, phi_y = mode_shape(x[fluid], k, depth)
    v[fluid, 0] += amplitude * omega * phi_x
    v[fluid, 1] += amplitude * omega * phi_y
    s.state.v.assign(v)
    return s, end, k, omega, amplitude


def run(length: float, spacing: float, periods: float, device: str, overrides: list[str], save: str = "",
        waves: int = 1, settle: float = 0.0) -> dict:
    s, end, k, omega, amplitude = make_solver(length, spacing, periods, device, overrides, waves, settle)
    depth = 0.5 * length
    t, eta, modal = [], [], []
    start = time.perf_counter()
    while s.time < end - 1e-9:
        info = s.step()
        t.append(info.time - settle)
        eta.append(0.5 * (info.gauges[0] + info.gauges[1]))
        fluid = s.state.kind.numpy() == FLUID
        modal.append(modal_amplitude(s.state.x.numpy()[fluid], s.state.v.numpy()[fluid], k, depth))
    wall = time.perf_counter() - start
    t, eta, modal = np.array(t), np.array(eta, dtype=float), np.array(modal)
    ok = np.isfinite(eta)
    model = lambda t, a, b, w, d, c: np.exp(-d * t) * (a * np.sin(w * t) + b * np.cos(w * t)) + c  # noqa: E731
    scale = amplitude * math.cos(k * 0.1 * length)
    (a, b, w, d, c), _ = curve_fit(model, t[ok], eta[ok], p0=(scale, 0.0, omega, 0.0, 0.0))
    up = zero_upcrossings(t[ok], eta[ok] - c)
    # the velocity's projection on the mode, a omega cos(omega t) at t = 0: the whole fluid, not two gauges
    (ma, mb, mw, md), _ = curve_fit(lambda t, a, b, w, d: np.exp(-d * t) * (a * np.cos(w * t) + b * np.sin(w * t)),
                                    t, modal, p0=(amplitude * omega, 0.0, omega, 0.0))
    if save:
        np.savez(save, t=t, eta=eta, modal=modal)
    return {"crossing_period": float(np.mean(np.diff(up))) if len(up) > 1 else float("nan"), "spacing": spacing,
            "particles": s.particles.count, "steps": len(t), "wall": wall,
            "omega": w, "omega_theory": omega, "error": w / omega - 1, "amplitude": math.hypot(a, b) / scale,
            "damping": d, "level": c, "overrides": overrides, "modal_error": mw / omega - 1,
            "modal_amplitude": math.hypot(ma, mb) / (amplitude * omega), "modal_damping": md}


def mode_shape(x: np.ndarray, k: float, depth: float) -> tuple[np.ndarray, np.ndarray]:
    """The mode's velocity shape phi at the particles x (y from the bottom): (-cosh(k y) sin(k x), sinh(k y)
    cos(k x)) / sinh(k h); the mode's velocity is a omega cos(omega t) phi."""
    X, Y = x[:, 0], x[:, 1]
    return (-np.cosh(k * Y) / math.sinh(k * depth) * np.sin(k * X),
            np.sinh(k * Y) / math.sinh(k * depth) * np.cos(k * X))


def modal_amplitude(x: np.ndarray, v: np.ndarray, k: float, depth: float) -> float:
    """sum v . phi / sum phi . phi over the fluid (`mode_shape`): a omega cos(omega t) for the linear standing
    wave."""
    phi_x, phi_y = mode_shape(x, k, depth)
    return float(np.sum(v[:, 0] * phi_x + v[:, 1] * phi_y) / np.sum(phi_x**2 + phi_y**2))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--device", default="cpu")
    p.add_argument("--length", type=float, default=1.0, help="the wavelength [m]; the water is half as deep")
    p.add_argument("--settle", type=float, default=0.0, help="seconds at rest (the lattice disorders) before the mode")
    p.add_argument("--waves", type=int, default=1, help="the tank's length in wavelengths (walls at antinodes)")
    p.add_argument("--spacing", type=float, default=0.02)
    p.add_argument("--periods", type=float, default=3.0)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--save", default="", help="write the series (t, eta, modal) to this .npz file")
    a = p.parse_args(argv)
    r = run(a.length, a.spacing, a.periods, a.device, a.set, a.save, a.waves, a.settle)
    settled = f", settled {a.settle:g} s" if a.settle else ""
    print(f"| {a.waves} x {a.length}{settled} | {r['spacing']} | {' '.join(r['overrides']) or 'as shipped'} | "
          f"{r['particles']} | "
          f"{2 * math.pi / r['omega']:.4f} | {r['crossing_period']:.4f} | {2 * math.pi / r['omega_theory']:.4f} | "
          f"{100 * r['error']:+.2f} % | "
          f"{r['amplitude']:.3f} | {r['damping']:.3f} | {1000 * r['level']:+.2f} | {100 * r['modal_error']:+.2f} % | "
          f"{r['modal_amplitude']:.3f} | {r['modal_damping']:.3f} | {r['wall']:.0f} s on {a.device} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
