"""Still water in a closed tank (cases/hydrostatic.toml as shipped): the pressure settles to rho g (h - y)."""

import os

import numpy as np
import pytest

from support import CASES
from mps_warp.analysis.validation import column_packing, hydrostatic_check
from mps_warp.case import load_case
from mps_warp.physics.solver import Solver


def test_hydrostatic_pressure_and_level(device):
    case = load_case(os.path.join(CASES, "hydrostatic.toml"))
    r = hydrostatic_check(Solver(case, device), window_start=0.5)
    l0 = case.spacing
    print(f"\nhydrostatic on {device}: bottom-wall pressure error {100 * r['bottom_wall_error']:+.2f} %, "
          f"bottom fluid row {100 * r['bottom_error']:+.2f} % of rho g (h - y), "
          f"top-row drift {r['top_row_drift'] / l0:+.2f} l0, mean-height drift {r['mean_height_drift'] / l0:+.3f} l0, "
          f"max |v| {r['max_velocity']:.3f} m/s, rms |v| {r['rms_velocity']:.3f} m/s")
    # At the bottom: the pressure the tank's bottom carries (its wall layer) within 2 %. The bottom fluid row
    # sits in the wall's support and depends on how the first rows settle onto the wall: +0.7 % as shipped,
    # +2.6 % with dt = 0.99 ms (docs/validation.md); within 3 %.
    assert abs(r["bottom_wall_error"]) < 0.02
    assert abs(r["bottom_error"]) < 0.03
    # the profile is hydrostatic below the surface layer: within 3 % down to 10 l0 under the surface
    deep = r["profile_y"] < r["depth"] - 10 * l0
    assert np.all(np.abs(r["profile_p"][deep] / r["profile_exact"][deep] - 1) < 0.03)
    # the surface does not drift: the water keeps its volume and level to a fraction of a spacing
    assert abs(r["top_row_drift"]) < 1.0 * l0
    assert abs(r["mean_height_drift"]) < 0.25 * l0
    # still water stays still up to the particle noise of MPS (a reference MPS code, MPS-Basic, shows
    # 0.25-0.35 m/s peaks and 0.07-0.09 m/s RMS on this tank; single surface particles here skate at up to
    # 0.7 m/s while the RMS is 0.025 m/s; see docs/validation.md)
    assert r["max_velocity"] < 1.0 and r["rms_velocity"] < 0.05


def test_column_packing_of_a_lattice_and_a_squeezed_one():
    l0, rows = 0.02, 15
    xs, ys = np.meshgrid(np.arange(0.0, 1.0, l0) + 0.5 * l0, np.arange(rows) * l0 + 0.5 * l0)
    x = np.c_[xs.ravel(), ys.ravel()]
    packing, top = column_packing(x, l0, (0.2, 0.8))
    assert packing == pytest.approx(1.0, abs=1e-12) and top == pytest.approx(rows * l0)
    squeezed = np.c_[x[:, 0], 0.5 * l0 + (x[:, 1] - 0.5 * l0) * 0.95]  # rows 0.95 l0 apart
    packing, top = column_packing(squeezed, l0, (0.2, 0.8))
    assert packing == pytest.approx(rows / (1 + 0.95 * (rows - 1)), rel=1e-12)
    assert top == pytest.approx(l0 + 0.95 * (rows - 1) * l0)
    # a dry stretch adds neither particles nor wetted area: half the columns empty, the packing unchanged
    half = x[x[:, 0] < 0.5]
    packing, top = column_packing(half, l0, (0.2, 0.8))
    assert packing == pytest.approx(1.0, abs=1e-12) and top == pytest.approx(0.5 * rows * l0)
