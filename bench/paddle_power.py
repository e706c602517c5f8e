"""Where the wave tank's missing height is lost: the power the paddle puts into the water against the energy flux of
the wave the gauges measure, and against linear theory's (issue 24, item 1).

    python bench/paddle_power.py [--case cases/wave_tank_coarse.toml] [--from 2.4] [--every 2] [--set KEY=VALUE ...]

Linear theory: a piston of stroke S gives the wave of height H (Biesel) whose energy flux E c_g, E = rho g H^2 / 8,
is exactly the mean power the paddle delivers (the evanescent near field carries none). So there are two ways for
the simulated wave to come out low:
  - the paddle delivers theory's power and the water loses part of it between the paddle and the gauges
    (dissipation: viscosity, shifting, collisions, the PPE's compressibility), or
  - the paddle delivers less power: the water pushes back on it less than theory's pressure (the fluid does not
    follow the paddle's face, or the face's pressure is off).
The script samples the paddle's face every `--every` steps: the horizontal force per metre of width
F = sum p l0 over the paddle's front column of wall particles (the face; the wall particles carry the PPE's pressure),
times the paddle's velocity, averaged over the whole periods from --from to the end; the hydrostatic part
rho g h^2 / 2 multiplies a velocity of zero mean, so only the wave's part remains. Prints the mean power, theory's
flux for the case's H, the flux of the wave at --gauge (its first harmonic; the surface there is the highest fluid
particle within half a spacing of it, plus l0 / 2), and the face's dynamic pressure against rho g H / 2.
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
from mps_warp.scene.particles import FLUID, PISTON, WALL

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--case", default=str(ROOT / "cases" / "wave_tank_coarse.toml"))
    p.add_argument("--device", default="cpu")
    p.add_argument("--from", dest="start", type=float, default=2.4, help="start of the averaging window [s]")
    p.add_argument("--every", type=int, default=2, help="sample the paddle every this many steps")
    p.add_argument("--gauge", type=float, default=1.0, help="where the wave's height is read [m from the paddle]")
    p.add_argument("--set", dest="overrides", action="append", default=[])
    args = p.parse_args()

    case = mw.load_case(args.case, ["output.vtk=false", *args.overrides])
    sim = mw.Simulation(case, device=args.device)
    solver = sim.solver
    walls = solver.walls
    phys = case.physics
    rho, g, l0 = phys.density, abs(phys.gravity[1]), case.spacing
    wave = regular_wave(case)
    h = wave.depth
    k, omega = wave.k, wave.omega

    group = walls.group.numpy()
    kind = solver.state.kind.numpy()
    x0 = solver.state.x.numpy()
    paddle = np.flatnonzero((group == PISTON) & (kind == WALL))
    face_x = x0[paddle, 0].max()
    face = paddle[np.abs(x0[paddle, 0] - face_x) < 0.25 * l0]
    face = face[x0[face, 1] < h]  # under the still water level: where the water can press
    print(f"{case.case.name}: l0 = {l0} m, {solver.state.count:,} particles, paddle face {len(face)} particles "
          f"(x = {face_x:.4f} m at rest), depth {h} m, H = {wave.height} m, T = {wave.period} s, stroke "
          f"{1000 * wave.stroke:.2f} mm, kh = {k * h:.2f}")

    fluid = kind == FLUID
    times, force, speed, face_p, eta = [], [], [], [], []
    started = time.perf_counter()
    for t in sim.samples(args.every):
        pr = solver.state.p.numpy()
        times.append(t)
        force.append(float(pr[face].sum() * l0))
        speed.append(walls.motion.velocity(t))
        face_p.append(pr[face].copy())
        xs = solver.state.x.numpy()
        column = fluid & (np.abs(xs[:, 0] - args.gauge) < 0.5 * l0)
        eta.append(float(xs[column, 1].max() + 0.5 * l0 - h) if column.any() else math.nan)
    wall = time.perf_counter() - started
    t = np.array(times)
    force, speed, face_p, eta = np.array(force), np.array(speed), np.array(face_p), np.array(eta)
    periods = math.floor((t[-1] - args.start) / wave.period)
    if periods < 1:
        raise SystemExit(f"the window from {args.start} s to {t[-1]:.3f} s holds no whole period")
    window = (t >= t[-1] - periods * wave.period)
    power = force * speed
    mean_power = float(np.trapezoid(power[window], t[window]) / (t[window][-1] - t[window][0]))
    cg = wave.group_velocity
    flux_theory = rho * g * wave.height ** 2 / 8 * cg
    print(f"steps sampled every {args.every}: {len(t):,} samples, {wall:.0f} s wall; window {t[window][0]:.3f}-"
          f"{t[window][-1]:.3f} s ({periods} periods)")
    print(f"paddle power: mean {mean_power:.4f} W/m; linear theory's flux for H = {wave.height} m: "
          f"{flux_theory:.4f} W/m ({100 * (mean_power / flux_theory - 1):+.1f} %); as a height, "
          f"sqrt(power / theory's) H = "
          f"{1000 * wave.height * math.sqrt(max(mean_power, 0) / flux_theory):.2f} mm")
    h1 = 2 * abs(harmonic(t[window], eta[window], omega))
    print(f"the wave at x = {args.gauge} m: first harmonic H1 = {1000 * h1:.2f} mm "
          f"({100 * (h1 / wave.height - 1):+.1f} % of theory's), its flux {rho * g * h1 ** 2 / 8 * cg:.4f} W/m "
          f"({100 * ((h1 / wave.height) ** 2 - 1):+.1f} %)")
    # the face's dynamic pressure: first harmonic of p - rho g (h - y) at each particle, against theory's
    # rho g (H/2) (the progressive part; the near field adds its own at the face, so this is a rough check)
    y = x0[face, 1]
    amp = np.array([abs(harmonic(t[window], face_p[window, m] - rho * g * (h - y[m]), omega))
                    for m in range(len(face))])
    order = np.argsort(-y)
    print("face dynamic pressure, first harmonic amplitude over rho g H / 2 (depth below the still level: ratio):")
    print("  " + ", ".join(f"{h - y[m]:.2f} m: {amp[m] / (rho * g * wave.height / 2):.3f}" for m in order[:: max(
        1, len(order) // 12)]))
    # the force's first harmonic and its phase after the paddle's speed (radiation in phase, added mass at 90 deg)
    f1 = harmonic(t[window], force[window], omega)
    u1 = harmonic(t[window], speed[window], omega)
    print(f"face force first harmonic {abs(f1):.3f} N/m; its phase after the paddle velocity's "
          f"{math.degrees(np.angle(f1 / u1)):.1f} deg (0: all radiated power; +-90: all added mass)")


if __name__ == "__main__":
    main()
