"""Helpers the tests share (fixtures live in conftest.py): the repository's paths, small case texts, a lattice
block, test-only operators (a Jacobi preconditioner object, a body stepped by a given torque law) and the
golden-state cases (tests/test_golden.py, tests/golden/make_golden.py)."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import warp as wp

import mps_warp  # noqa: F401  (quiets Warp's log before wp.init)

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = os.path.join(REPO, "cases")
GOLDEN = os.path.join(REPO, "tests", "golden")
wp.init()
HAS_CUDA = wp.is_cuda_available()
DEVICES = ["cpu"] + (["cuda:0"] if HAS_CUDA else [])  # every test that takes `device` runs on each

# The smallest valid case: a 0.1 m x 0.1 m block of water in a 0.2 m tank at l0 = 0.01 m.
MINIMAL = """
[particles]
spacing = 0.01
[time]
end = 0.1
dt = 0.001
[tank]
width = 0.2
height = 0.2
[[fluid]]
x = [0.0, 0.1]
y = [0.0, 0.1]
"""

# A 0.3 m tank with 0.2 m of water at l0 = 0.02 m (150 fluid particles): the PPE and multigrid tests' case.
SMALL = """
[particles]
spacing = 0.02
[time]
end = 0.01
dt = 0.001
velocity_scale = 1.0
[tank]
width = 0.3
height = 0.3
[[fluid]]
x = [0.0, 0.3]
y = [0.0, 0.2]
"""


def lattice_block(nx: int, ny: int, spacing: float) -> np.ndarray:
    """Positions (N, 3) of an nx x ny square lattice, cell-centred at (i + 1/2) spacing."""
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    x = np.zeros((nx * ny, 3))
    x[:, 0] = (i.ravel() + 0.5) * spacing
    x[:, 1] = (j.ravel() + 0.5) * spacing
    return x


@wp.kernel
def inverse_diagonal(r: wp.array(dtype=Any), diag: wp.array(dtype=Any), z: wp.array(dtype=Any)):
    """z = D^-1 r."""
    i = wp.tid()
    z[i] = r[i] / diag[i]


class Jacobi:
    """z = D^-1 r through ConjugateGradient's generic `apply` path (the solver fuses Jacobi into its own kernels
    when given no preconditioner: the two must agree bit for bit)."""

    def __init__(self, diag: wp.array):
        self.diag = diag

    def apply(self, r: wp.array, z: wp.array) -> None:
        wp.launch(inverse_diagonal, dim=r.shape[0], device=r.device, inputs=[r, self.diag, z])


def integrate(body, torque_of_angle, dt: float, steps: int) -> np.ndarray:
    """Advance a physics.bodies.RigidBody with a given torque law (no fluid): rows (t, angle, angular velocity)."""
    rows = []
    t = 0.0
    for _ in range(steps):
        body.drift(t, dt)
        t += dt
        body.force = np.zeros(2) - body.mass * body.gravity  # no net force
        body.torque = float(torque_of_angle(body.q[2]))
        body.kick(dt)
        rows.append((t, body.q[2], body.velocity[2]))
    return np.array(rows)


# name -> (case file under cases/, overrides, steps). 12 steps pass one rebuild of the multigrid's kept coarse
# operators (ppe.multigrid_every = 10) and the kept neighbour list's first rebuilds.
GOLDEN_CASES = {
    "dam_break": ("dam_break.toml", [], 20),
    "dam_break_reordered": ("dam_break.toml", ["particles.reorder_every=5"], 20),
    "hydrostatic": ("hydrostatic.toml", [], 12),
    "static_heel": ("static_heel.toml", [], 12),
    "roll_decay_coarse": ("roll_decay_coarse.toml", [], 12),
    "wave_tank_short": ("wave_tank_short.toml", [], 12),
    "wave_tank_coarse": ("wave_tank_coarse.toml", [], 12),
    "extreme_body_30deg": ("extreme/body_30deg.toml", [], 12),
    "extreme_body_heavy": ("extreme/body_heavy.toml", [], 12),
    "extreme_body_light": ("extreme/body_light.toml", [], 12),
    "extreme_dam_break_impact": ("extreme/dam_break_impact.toml", [], 12),
    "extreme_sloshing_resonant": ("extreme/sloshing_resonant.toml", [], 12),
    "extreme_steep_wave": ("extreme/steep_wave.toml", [], 12),
    "rolling_box_coarse": ("rolling_box.toml", ["particles.spacing=0.025", "time.dt=0.002"], 12),
    "roll_decay_coarsened": ("roll_decay.toml", ["particles.spacing=0.02", "time.dt=0.001"], 12),
}

FIELDS = ("x", "v", "p", "n", "surface")


def golden_spacing(path: str, overrides: list[str]) -> float:
    """The golden case's particle spacing l0 [m] (the scale of its CUDA tolerance on positions)."""
    from mps_warp.case import load_case

    return load_case(os.path.join(CASES, path), overrides).spacing


def golden_run(path: str, overrides: list[str], steps: int, device: str) -> dict[str, np.ndarray]:
    """The case for `steps` steps: the particle fields at the end in the initial particle order, and every
    step's diagnostics (time, dt, CG iterations and residual, largest speed, surface count, gauges, paddle,
    bodies)."""
    from mps_warp.case import load_case
    from mps_warp.physics.solver import Solver

    case = load_case(os.path.join(CASES, path), overrides)
    solver = Solver(case, device)
    rows = [solver.step() for _ in range(steps)]
    state = solver.state.to_numpy()
    out = {name: solver.initial_order(state[name]) for name in FIELDS}
    for name in ("time", "dt", "cg_iterations", "cg_residual", "max_velocity", "surface_count", "paddle"):
        out[name] = np.array([getattr(r, name) for r in rows])
    out["gauges"] = np.array([r.gauges for r in rows], dtype=float).reshape(steps, -1)
    out["bodies"] = np.array([r.bodies for r in rows], dtype=float).reshape(steps, -1)
    return out
