"""Still water's level at the gauges and the water's volume (docs/wave_tank.md, "The mean level in still water";
bench/mean_level.py).

The columns: the paper tank's scheme (cases/wave_tank.toml) in 0.2 m x 0.9 m of still water, the paddle held, every
gauge of the case moved into the column (0.06-0.14 m), with the density term measured three ways:
- "shipped": the case's own keys, the Wendland measure at 3.1 l0 with the row under the surface compared with the
  lattice's row there (ppe.density_surface_row);
- "wendland": the Wendland measure at 2.1 l0, without the row's comparison;
- "eq6": eq. (6)'s number density (ppe.density_weight = "mps", the paper's and the coarse cases').
The two comparison schemes keep the shift as the coarse cases have it (a speed floor of 0.1 m/s, the tangential shift
below 0.97 n0), as they were measured: without the floor still water is hardly shifted, and eq. (6)'s n then spreads
the 90-row column by 0.03 % instead of 0.3 % in 1 s (the disorder its weight reads as compression is the floor's).
At l0 = 0.02 m (45 spacings deep, 450 fluid particles, 2 s in 1,429 steps of 1.4 ms) the gauge reads where the
water's top row is (its mean over the run within 0.05 l0 of the top row's mean height + l0 / 2), and issue 24's goal
is still water read 0 within 0.1 l0 at every step (the shipped scheme: -0.00 to +0.07 l0); eq. (6)'s n reads -0.18
l0, a strict xfail, so that a change that makes it hold is seen. At l0 = 0.01 m (90 spacings deep, 1 s in 1,111
steps of 0.9 ms) the Lagrangian rows' vertical strain, fitted over the whole column: the Wendland measures keep it
under 0.1 %, eq. (6)'s n spreads the water out by about 0.3 % within the first second, as its weight reads the
particles' disorder as compression (0.5 l0 of level at 225 rows, +1.8 mm at the paper tank's gauges before the paper
tank shipped the measure)."""

import os

import numpy as np
import pytest

from support import CASES
from mps_warp.case import load_case
from mps_warp.physics.solver import Solver
from mps_warp.physics.wavemaker import still_water_depth
from mps_warp.scene.particles import FLUID

BASE = ["output.vtk=false", "wavemaker.kind=none", "tank.width=0.2", "beach.enabled=false", "fluid[0].x=[0.0,0.2]"]
COARSE = ["particles.spacing=0.02", "time.dt=0.0014", "time.end=2.0"]
DEEP = ["particles.spacing=0.01", "time.dt=0.0009", "time.end=1.0"]
RULE_BIAS = 0.05  # l0: the gauge against the top row's mean height + l0 / 2
GOAL = 0.1  # l0: issue 24's bound on still water's reading
STRAIN = 0.1e-2  # the Wendland measure's bound on the still column's vertical strain (measured: under 0.03 % over 10 s)


def column_case(spacing: list[str], extra: list[str] = ()):
    """The case in the column, with each of its gauges moved into it."""
    path = os.path.join(CASES, "wave_tank.toml")
    gauges = len(load_case(path).gauge)
    placed = [f"gauge[{k}].x={x:.4f}" for k, x in enumerate(np.linspace(0.06, 0.14, gauges))]
    return load_case(path, BASE + spacing + placed + list(extra))


def run_column(case):
    """Every step's gauge readings [l0], the top row's mean height + l0 / 2 - h [l0] (the particles that started in
    the top row between 0.02 and 0.18 m), and the fluid's vertical strain at the end (the Lagrangian heights' rise
    fitted as a straight line of their start heights)."""
    s = Solver(case, "cpu")
    l0, h = case.spacing, still_water_depth(case)
    x0 = s.particles.x
    fluid = s.particles.kind == FLUID
    top = np.flatnonzero(fluid & (np.abs(x0[:, 1] - (h - 0.5 * l0)) < 1e-6 * l0) & (x0[:, 0] > 0.02)
                         & (x0[:, 0] < 0.18))
    gauges, row = [], []
    while s.time < case.time.end - 1e-9:
        info = s.step()
        gauges.append(np.array(info.gauges) / l0)
        y = s.initial_order(s.state.x.numpy())[top, 1]
        row.append((y.mean() + 0.5 * l0 - h) / l0)
    y = s.initial_order(s.state.x.numpy())[fluid, 1]
    strain = np.polyfit(x0[fluid, 1], y - x0[fluid, 1], 1)[0]
    return np.array(gauges), np.array(row), strain


FLOOR = ["shifting.minimum_speed=0.1", "shifting.near_surface=0.97"]  # the coarse cases' shift
SCHEMES = {"shipped": [],
           "wendland": ["ppe.density_weight=wendland", "ppe.density_radius=2.1", "ppe.density_surface_row=false"]
           + FLOOR,
           "eq6": ["ppe.density_weight=mps", "ppe.density_surface_row=false"] + FLOOR}


@pytest.fixture(scope="module", params=list(SCHEMES))
def column(request):
    return request.param, run_column(column_case(COARSE, SCHEMES[request.param]))


def test_gauge_reads_the_top_row_in_still_water(column):
    scheme, (gauges, row, _) = column
    assert np.isfinite(gauges).all()
    # its mean over the run (the top row's sloshing moves the two apart by up to 0.15 l0 at a step)
    print(f"\n{scheme}: gauges {np.round(gauges.mean(axis=0), 3)} l0, top row {row.mean():+.3f} l0 (means over 2 s)")
    assert np.abs(gauges.mean(axis=0) - row.mean()).max() < RULE_BIAS


def test_still_water_reads_zero_at_the_gauges(column, request):
    scheme, (gauges, _, _) = column
    if scheme == "eq6":
        request.applymarker(pytest.mark.xfail(strict=True, reason="eq. (6)'s n in the density term: the top row "
                                              "sinks 0.12-0.20 l0 at 45 rows (docs/wave_tank.md)"))
    late = gauges[len(gauges) // 2:].mean(axis=0)
    print(f"\n{scheme} at l0 = 0.02 m: readings {gauges.min():+.3f} to {gauges.max():+.3f} l0 over 2 s, means over "
          f"the second {late.min():+.3f} to {late.max():+.3f}")
    # at every step (the shipped scheme's readings scattered by up to 0.13 l0 at a step with the shift's speed
    # floor, and only its means held; without the floor they stay within 0.07 l0)
    assert np.abs(gauges).max() < GOAL


@pytest.mark.parametrize("weight", list(SCHEMES))
def test_deep_still_water_keeps_its_volume(weight):
    """90 rows of still water for 1 s: the Wendland measures keep the column's height; eq. (6)'s n expands it (the
    cause of the paper-scale tank's +1.8 mm before it shipped the Wendland measure), which shows that this test can
    tell the two apart."""
    gauges, _, strain = run_column(column_case(DEEP, SCHEMES[weight]))
    late = gauges[len(gauges) // 2:].mean(axis=0)
    print(f"\n{weight}: vertical strain {strain * 100:+.3f} %, gauges' mean {late.mean():+.3f} l0 over 0.5-1 s")
    if weight != "eq6":
        assert abs(strain) < STRAIN
        assert np.abs(late).max() < GOAL
    else:
        assert strain > 2 * STRAIN
