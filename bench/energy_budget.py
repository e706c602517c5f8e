"""Where a standing wave's energy goes: the mechanical energy each stage of the step adds or removes.

    python bench/energy_budget.py [--device cpu] [--spacing 0.02] [--periods 3] [--set KEY=VALUE ...]

The closed tank of bench/standing_wave.py (L = 1 m, h = 0.5 m, the mode started at its velocity peak over flat water)
carries the energy E_w = rho g a^2 L / 4 per metre of width (linear theory; the start is all kinetic). The fluid's
mechanical energy is E = sum m (|v|^2 / 2 - g . x), m = rho l0^2, counted against the still water's (the lattice at
rest). After every stage that moves fluid particles (predictor, collision, corrector, shifting) the change of E is
added to that stage's account. In exact incompressible flow without viscosity the predictor (gravity) and the
corrector (pressure) exchange energy and their sum stays zero; what a stage keeps is what it adds to or removes
from the wave. The compression energy of the PPE's density term is not in E, so short-time sums carry its exchange;
over whole periods it averages out.

Prints E_w(t) / E_w at each period, then each stage's total over the run divided by E_w (negative: energy
removed), the equivalent amplitude damping rate d = -dE / (2 E dt) and the wall time.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np
import warp as wp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from standing_wave import make_solver, theory  # noqa: E402

from mps_warp.scene.particles import FLUID  # noqa: E402
from stage_timing import instrumented  # noqa: E402

MOVING = ("predictor", "collision", "corrector", "shifting")


class EnergyMeter:
    """A stage hook (bench/stage_timing.py): runs each stage and books the change of the fluid's mechanical energy to it."""

    def __init__(self, solver, rest_energy: float):
        self.mass = solver.case.physics.density * solver.case.spacing ** solver.case.physics.dimensions
        self.g = np.array([*solver.case.physics.gravity, 0.0])
        self.rest = rest_energy
        self.account = {name: 0.0 for name in MOVING}
        self.solver = solver

    def energy(self) -> float:
        s = self.solver.state
        fluid = s.kind.numpy() == FLUID  # now: the memory order changes every particles.reorder_every steps
        x, v = s.x.numpy()[fluid], s.v.numpy()[fluid]
        return float(self.mass * (0.5 * np.sum(v * v) - np.sum(x @ self.g))) - self.rest

    def __call__(self, name, fn, dt, device):
        if name not in MOVING:
            fn(dt)
            return
        before = self.energy()
        fn(dt)
        wp.synchronize_device(device)
        self.account[name] += self.energy() - before


def run(spacing: float, periods: float, settle: float, device: str, overrides: list[str]) -> dict:
    """Settle two copies of the tank at rest for `settle` seconds (the same steps, so the same state), give one the
    mode's velocity (added to what it has, at its particles' positions), then run both `periods` periods with the
    stage accounts. The wave's energy is the difference of the two copies' energies."""
    period = 2 * math.pi / theory(1.0)[1]
    runs = [make_solver(1.0, spacing, periods + settle / period + 0.01, device, overrides) for _ in range(2)]
    _, _, k, omega, amplitude = runs[0]
    solvers = [r[0] for r in runs]
    depth = 0.5
    for s in solvers:
        s.state.v.zero_()
        while s.time < settle - 1e-9:
            s.step()
    wave, rest = solvers
    fluid = wave.state.kind.numpy() == FLUID
    x, v = wave.state.x.numpy(), wave.state.v.numpy()
    X, Y = x[fluid, 0], x[fluid, 1]
    v[fluid, 0] += -amplitude * omega * np.cosh(k * Y) / math.sinh(k * depth) * np.sin(k * X)
    v[fluid, 1] += amplitude * omega * np.sinh(k * Y) / math.sinh(k * depth) * np.cos(k * X)
    wave.state.v.assign(v)
    mass = wave.case.physics.density * spacing ** wave.case.physics.dimensions
    x0 = rest.state.x.numpy()[fluid]
    reference = float(-mass * np.sum(x0 @ np.array([*wave.case.physics.gravity, 0.0])))
    meters = [EnergyMeter(s, reference) for s in solvers]
    for s, m in zip(solvers, meters):
        instrumented(s, m).__enter__()  # for the rest of the run
    energies = [[m.energy()] for m in meters]
    start = time.perf_counter()
    end = settle + periods * 2 * math.pi / omega
    while wave.time < end - 1e-9:
        for s, m, e in zip(solvers, meters, energies):
            s.step()
            e.append(m.energy())
    return {"wave": np.array(energies[0]), "rest": np.array(energies[1]),
            "account": [dict(m.account) for m in meters], "stages": wave.stage_names,
            "wall": time.perf_counter() - start, "dt": wave.case.time.dt, "period": 2 * math.pi / omega,
            "count": wave.particles.count, "e_theory": wave.case.physics.density * 9.81 * amplitude**2 / 4}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--device", default="cpu")
    p.add_argument("--spacing", type=float, default=0.02)
    p.add_argument("--periods", type=float, default=3.0)
    p.add_argument("--settle", type=float, default=1.0, help="seconds at rest before the wave is started")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    a = p.parse_args(argv)
    r = run(a.spacing, a.periods, a.settle, a.device, a.set)
    wave = r["wave"] - r["rest"]  # the wave's energy: the copy with the wave less the copy at rest
    e_w = wave[0]
    per = int(round(r["period"] / r["dt"]))
    print(f"l0 = {a.spacing} m, {r['count']} particles, overrides: {' '.join(a.set) or 'none'}, settled "
          f"{a.settle} s")
    print(f"E_w (linear theory) {r['e_theory']:.4f} J/m, at the start {e_w:.4f} J/m; the copy at rest drifts "
          f"{(r['rest'][-1] - r['rest'][0]) / e_w:+.3f} E_w")
    means = [wave[m * per:(m + 1) * per].mean() / e_w for m in range(len(wave) // per)]
    print("wave energy / E_w, mean over each period: " + ", ".join(f"{m:.3f}" for m in means))
    if len(means) > 1 and means[-1] > 0 and means[0] > 0:
        rate = -math.log(means[-1] / means[0]) / (2 * (len(means) - 1) * r["period"])
        print(f"amplitude damping rate from the period means: {rate:.3f} 1/s")
    duration = (len(wave) - 1) * r["dt"]
    print("| stage | change with the wave / E_w | at rest / E_w | the wave's share / E_w | as a damping rate [1/s] |")
    print("|---|---|---|---|---|")
    for name in MOVING:
        if name in r["stages"]:
            a_w, a_r = r["account"][0][name], r["account"][1][name]
            share = a_w - a_r
            print(f"| {name} | {a_w / e_w:+.3f} | {a_r / e_w:+.3f} | {share / e_w:+.3f} | "
                  f"{-share / (2 * e_w * duration):+.3f} |")
    print(f"{len(wave) - 1} steps each after settling, {r['wall']:.0f} s on {a.device}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
