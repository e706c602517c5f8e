"""The short flume's checks with any case overrides, for trying a scheme before it becomes a default.

    python bench/flume_check.py [--device cpu] [--set KEY=VALUE ...]

Runs cases/wave_tank_short.toml (as tests/test_wave_tank.py does) and prints one line: the 0.8 m gauge's first
harmonic H1 / H, spectral period and phase lag; the deepest fluid particle behind the beach's face [l0]; the
interior number density at the end over the first step's (the test's volume measure); and a measure of the water's
volume that does not use n: over the flat bottom (0.3-2.0 m) the particles per column of width l0 times l0^2 over
the column's wetted area (its top particle's y + l0 / 2, the lattice's own rule). On the initial lattice that
ratio is 1; over 1, the particles sit closer than l0 (the water has lost volume); the mean level is the mean
column top, against the still water's.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from mps_warp.analysis.validation import column_packing  # noqa: E402
from mps_warp.case import load_case  # noqa: E402
from mps_warp.scene.particles import FLUID, beach_polygon, inside_polygon  # noqa: E402
from mps_warp.analysis.report import analyse_gauge, steady_window  # noqa: E402
from mps_warp.physics.solver import Solver  # noqa: E402
from mps_warp.physics.wavemaker import regular_wave  # noqa: E402

FLAT = (0.3, 2.0)  # m: the flat bottom between the paddle's near field and the beach's toe (2.2 m)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--set", action="append", default=[], dest="overrides", metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    case = load_case(os.path.join(HERE, "..", "cases", "wave_tank_short.toml"), ["output.vtk=false"] + args.overrides)
    s = Solver(case, args.device)
    l0 = case.spacing
    still = max(b.y[1] for b in case.fluid)
    t, eta, start = [], [], None
    wall = time.perf_counter()
    while s.time < case.time.end - 1e-9:
        info = s.step()
        if start is None:
            fluid = s.state.kind.numpy() == FLUID
            start = s.state.n.numpy()[fluid], s.state.surface.numpy()[fluid] == 1
        t.append(info.time)
        eta.append(info.gauges[0])
    wall = time.perf_counter() - wall
    wave = regular_wave(case)
    t, eta = np.array(t), np.array(eta, dtype=float)
    xg = case.gauge[0].x
    r = analyse_gauge(t, eta, xg, wave, steady_window(case, wave, xg, t[-1]), case.gauge[0].name)
    fluid = s.state.kind.numpy() == FLUID  # the memory order changes every particles.reorder_every steps
    xs = s.state.x.numpy()[fluid]
    behind = inside_polygon(xs[:, 0], xs[:, 1], beach_polygon(case))
    depth = (case.beach.slope * (xs[:, 0] - case.beach.toe) - xs[:, 1]) / np.hypot(1.0, case.beach.slope)
    deepest = float(depth[behind].max() / l0) if behind.any() else 0.0
    n_end, surface_end = s.state.n.numpy()[fluid], s.state.surface.numpy()[fluid] == 1
    n_ratio = n_end[~surface_end].mean() / start[0][~start[1]].mean()
    packing, level = column_packing(xs, l0, FLAT)
    print(f"| {' '.join(args.overrides) or 'as shipped'} | {r.harmonic_height / wave.height:.3f} | "
          f"{r.spectral_period:.4f} | {r.phase_lag:+.1f} | {deepest:.2f} | {100 * (n_ratio - 1):+.2f} % | "
          f"{100 * (packing - 1):+.2f} % | {1000 * (level - still):+.1f} | {wall:.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
