"""Still water's level at the gauges: what the gauge reads is where the top row of particles is, and that row moves
with the water's volume (docs/wave_tank.md, "The mean level in still water"; bench/mean_level.py).

The column: the paper tank's scheme (cases/wave_tank.toml) in 0.2 m x 0.9 m of still water at l0 = 0.02 m (45
spacings deep, 450 fluid particles, 2 s in 1,429 steps of 1.4 ms), gauges at 0.06 and 0.1 m. Measured there over 10 s
(CPU, one Warp thread): the gauge reads -0.09 to -0.20 l0, the top row's own drift -0.12 to -0.20 l0, the highest
particle over the window sits 0.00-0.02 l0 over the window's columns' mean top, and the water's column packing is
1.004-1.006 (it has lost volume).
- The gauge's rule adds little of its own: its mean over the run within 0.05 l0 of the top row's mean height + l0 / 2
  (its max over the window is biased by the row's vertical scatter; at a step the row's sloshing moves the two up
  to 0.15 l0 apart).
- Still water reading 0 within 0.1 l0 (issue 24's goal) fails today, from the water's volume change, not from the
  gauge: marked xfail (strict), so that a scheme that keeps the volume turns it into a failure to be unmarked."""

import os

import numpy as np
import pytest

from support import CASES
from mps_warp.case import load_case
from mps_warp.physics.solver import Solver
from mps_warp.physics.wavemaker import still_water_depth
from mps_warp.scene.particles import FLUID

COLUMN = ["output.vtk=false", "wavemaker.kind=none", "tank.width=0.2", "beach.enabled=false", "fluid[0].x=[0.0,0.2]",
          "gauge[0].x=0.06", "gauge[1].x=0.1", "particles.spacing=0.02", "time.dt=0.0014", "time.end=2.0"]
RULE_BIAS = 0.05  # l0: the gauge against the top row's mean height + l0 / 2
GOAL = 0.1  # l0: issue 24's bound on still water's reading


@pytest.fixture(scope="module")
def column():
    """Every step's gauge readings [l0] and the top row's mean height + l0 / 2 - h [l0] (the particles that started in
    the top row, between 0.02 and 0.18 m)."""
    case = load_case(os.path.join(CASES, "wave_tank.toml"), COLUMN)
    s = Solver(case, "cpu")
    l0, h = case.spacing, still_water_depth(case)
    x0 = s.particles.x
    top = np.flatnonzero((s.particles.kind == FLUID) & (np.abs(x0[:, 1] - (h - 0.5 * l0)) < 1e-6 * l0)
                         & (x0[:, 0] > 0.02) & (x0[:, 0] < 0.18))
    gauges, row = [], []
    while s.time < case.time.end - 1e-9:
        info = s.step()
        gauges.append(np.array(info.gauges) / l0)
        y = s.initial_order(s.state.x.numpy())[top, 1]
        row.append((y.mean() + 0.5 * l0 - h) / l0)
    return np.array(gauges), np.array(row)


def test_gauge_reads_the_top_row_in_still_water(column):
    gauges, row = column
    assert np.isfinite(gauges).all()
    # its mean over the run (the top row's sloshing moves the two apart by up to 0.15 l0 at a step)
    print(f"\nstill water: gauges {gauges.mean(axis=0)} l0, top row {row.mean():+.3f} l0 (means over 2 s)")
    assert np.abs(gauges.mean(axis=0) - row.mean()).max() < RULE_BIAS


@pytest.mark.xfail(strict=True, reason="the water's volume changes (column packing 1.004-1.006 at l0 = 0.02 m): the "
                                       "top row sinks 0.12-0.20 l0 (docs/wave_tank.md)")
def test_still_water_reads_zero_at_the_gauges(column):
    gauges, _ = column
    assert np.abs(gauges).max() < GOAL
