"""The golden-state cases (tests/test_golden.py, tests/golden/make_golden.py): every shipped CPU case, and the
paper-scale cases at a coarse spacing, for a few steps."""

from __future__ import annotations

import os

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = os.path.join(REPO, "cases")
GOLDEN = os.path.join(REPO, "tests", "golden")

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


def golden_run(path: str, overrides: list[str], steps: int, device: str) -> dict[str, np.ndarray]:
    """The case for `steps` steps: the particle fields at the end in the initial particle order, and every
    step's diagnostics (time, dt, CG iterations and residual, largest speed, surface count, gauges, paddle,
    bodies)."""
    from mps_warp.case import load_case
    from mps_warp.solver import Solver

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
