"""The stiff and extreme cases of issue 6: run each, record its outcome and figures, write docs/extreme.md.

    python bench/extreme.py [--device cpu] [--only NAME,...] [--table docs/extreme.md]

Each run either completes or stops with the solver's diagnosis (SimulationError: NaN or Inf, runaway velocity,
CG not converging, a particle out of the domain, a body at a wall) or is refused before it starts (CaseError,
e.g. a time step above the Courant limit). Figures per run:
- max |v|: the largest fluid speed over the run, and the Courant number dt max|v| / l0 it gives at the case's dt;
- past a wall's face: the most fluid particles found outside the tank's inner rectangle (x < the piston's face,
  x > width, y < 0) at a sampled step (every 10 steps), and the deepest of them in spacings: the wall particles'
  centres lie half a spacing beyond the face, so a depth under 0.5 l0 is within the wall's own half-spacing, not
  through it;
- volume: the change of the fluid's volume estimated from the number density, V ~ N l0^2 n0 / <n>, the mean over
  fluid particles not on the free surface, last sample against the first;
- peak wall pressure (dam-break impact): the largest pressure of a wall particle of the right wall.
"""

from __future__ import annotations

import argparse
import datetime
import os
import time

import numpy as np
import warp as wp

import mps_warp
from mps_warp.case import load_case
from mps_warp.errors import CaseError, SimulationError
from mps_warp.scene.particles import FLUID, WALL
from mps_warp.physics.solver import Solver

HERE = os.path.dirname(os.path.abspath(__file__))
CASES = os.path.join(HERE, "..", "cases")
EXTREME = os.path.join(CASES, "extreme")

RUNS = [  # name, case file, overrides, what it checks
    ("dam_break_impact", f"{EXTREME}/dam_break_impact.toml", [], "wall impact and overturning jet"),
    ("sloshing_resonant", f"{EXTREME}/sloshing_resonant.toml", [], "resonant sloshing, 5.5 periods"),
    ("steep_wave", f"{EXTREME}/steep_wave.toml", [], "H/L = 0.094 breaking on the beach"),
    ("body_30deg", f"{EXTREME}/body_30deg.toml", [], "body released at 30 deg"),
    ("body_light", f"{EXTREME}/body_light.toml", [], "body at 1/3 of its displacement"),
    ("body_heavy", f"{EXTREME}/body_heavy.toml", [], "body at 3x its displacement"),
    ("dt_at_limit", f"{CASES}/hydrostatic.toml", ["time.dt=0.00127"], "dt at the gravity-number limit (0.04)"),
    ("dt_above_limit", f"{CASES}/hydrostatic.toml", ["time.dt=0.002"],
     "dt = 2 ms: at the Courant limit, above the gravity-number limit"),
    ("dt_above_limit_forced", f"{CASES}/hydrostatic.toml", ["time.dt=0.002", "time.gravity_number=0.1"],
     "dt = 2 ms (dt sqrt(g/l0) = 0.063), the gravity check loosened"),
    ("gamma_0", f"{CASES}/hydrostatic.toml", ["ppe.gamma=0.0"], "mixed source without its density term"),
    ("gamma_1", f"{CASES}/hydrostatic.toml", ["ppe.gamma=1.0"], "mixed source = density source (9)"),
    ("inviscid", f"{CASES}/dam_break.toml", ["physics.viscosity=0.0"], "no viscosity"),
    ("viscous", f"{CASES}/dam_break.toml", ["physics.viscosity=0.01"], "nu = 1e-2 m^2/s (10^4 x water), dt as shipped"),
    ("viscous_dt", f"{CASES}/dam_break.toml", ["physics.viscosity=0.01", "time.dt=0.0003"],
     "nu = 1e-2 m^2/s, dt within the diffusion limit"),
    ("coarse", f"{CASES}/dam_break.toml", ["particles.spacing=0.01"], "a / 10"),
    ("fine", f"{CASES}/dam_break.toml", ["particles.spacing=0.0025", "time.dt=0.00025"], "a / 40"),
]


def interior_density(s, n0) -> float:
    n, surf = s.state.n.numpy(), s.state.surface.numpy()
    keep = (s.state.kind.numpy() == FLUID) & (surf == 0)
    return float(n[keep].mean() / n0) if keep.any() else float("nan")


def run_one(name, path, overrides, device):
    row = {"name": name, "outcome": "", "t": 0.0, "steps": 0, "wall": 0.0, "vmax": 0.0, "courant": 0.0,
           "escaped": 0, "beyond": 0.0, "volume": float("nan"), "peak_wall_p": float("nan"), "body": ""}
    try:
        case = load_case(path, overrides + ["output.vtk=false"])
        s = Solver(case, device)
    except CaseError as e:
        row["outcome"] = f"refused: {e}"
        return row
    l0, tank = case.spacing, case.tank
    first = None
    t0 = time.perf_counter()
    try:
        while s.time < case.time.end - 1e-9 * case.time.end:
            info = s.step()
            row["vmax"] = max(row["vmax"], info.max_velocity)
            if info.step % 10 == 0 or info.step == 1:
                kind, x_all = s.state.kind.numpy(), s.state.x.numpy()  # (the memory order changes: reorder)
                fluid, right_wall = kind == FLUID, (kind == WALL) & (x_all[:, 0] > tank.width)
                x = x_all[fluid]
                left = s.walls.motion.position(s.time) if s.walls.active else 0.0  # the piston's face
                beyond = np.maximum.reduce([left - x[:, 0], x[:, 0] - tank.width, -x[:, 1]])  # past a wall's face [m]
                row["escaped"] = max(row["escaped"], int((beyond > 0).sum()))
                row["beyond"] = max(row["beyond"], float(beyond.max()) / l0)
                density = interior_density(s, 1.0)
                first = density if first is None else first
                row["volume"] = first / density - 1.0
                if right_wall.any():
                    row["peak_wall_p"] = np.nanmax([row["peak_wall_p"], s.state.p.numpy()[right_wall].max()])
        row["outcome"] = "completed"
    except SimulationError as e:
        row["outcome"] = f"stopped: {e}"
    row["t"], row["steps"], row["wall"] = s.time, s.step_count, time.perf_counter() - t0
    for b in s.bodies:
        lowest = float(b.outline()[:, 1].min())
        row["body"] += (f"{b.name}: cog y {b.q[1] - b.q0[1]:+.3f} m from the start, angle {np.degrees(b.q[2]):+.1f} "
                        f"deg, keel {lowest:.3f} m above the bottom, fluid force y {b.force[1]:.0f} N/m (weight "
                        f"{b.mass * 9.8:.0f}) ")
    row["courant"] = case.time.dt * row["vmax"] / l0
    return row


def markdown(rows, device_name) -> str:
    lines = [f"| case | what | outcome | t reached [s] | steps | wall [s] | max fluid speed [m/s] (Courant at dt) | "
             f"fluid past a wall's face (deepest) | volume change | peak right-wall pressure [Pa] | body at the end |", "|---" * 11 + "|"]
    what = {r[0]: r[3] for r in RUNS}
    for r in rows:
        outcome = r["outcome"].replace("|", "/")
        vol = f"{100 * r['volume']:+.2f} %" if np.isfinite(r["volume"]) else "-"
        peak = f"{r['peak_wall_p']:.0f}" if np.isfinite(r["peak_wall_p"]) else "-"
        through = f" ({r['beyond']:.2f} l0)" if r["escaped"] else ""
        lines.append(f"| `{r['name']}` | {what[r['name']]} | {outcome} | {r['t']:.3f} | {r['steps']} | "
                     f"{r['wall']:.1f} | {r['vmax']:.3f} ({r['courant']:.2f}) | {r['escaped']}{through} | {vol} | {peak} | "
                     f"{r['body'] or '-'} |")
    return (f"Measured {datetime.date.today()} on {device_name}, warp-lang {wp.config.version} "
            f"(`python bench/extreme.py`).\n\n" + "\n".join(lines) + "\n")


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--device", default="cpu")
    p.add_argument("--only", default="")
    p.add_argument("--table", default=None)
    a = p.parse_args(argv)
    device = wp.get_device(a.device)
    name = device.name if device.is_cuda else "CPU (1 thread, the 2-core machine)"
    only = set(filter(None, a.only.split(",")))
    rows = []
    for run in RUNS:
        if only and run[0] not in only:
            continue
        r = run_one(run[0], run[1], run[2], device)
        print(r, flush=True)
        rows.append(r)
    text = markdown(rows, name)
    print(text)
    if a.table:
        with open(a.table, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
