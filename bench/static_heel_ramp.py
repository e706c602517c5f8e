"""The static heel reached by turning the box from upright (a check of the initial lattice's part in the moment):
the box starts upright on the lattice, turns smoothly to the heel over `--ramp` seconds (prescribed roll, a
half-cosine) and is held there; the moment over the last half of the run against hydrostatics.

    python bench/static_heel_ramp.py --angles 1 2 [--ramp 0.2] [--end 1.0] [--scheme difference] [--set ...]
"""

from __future__ import annotations

import argparse
import math
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
sys.path.insert(0, HERE)

from static_heel import CASE, SCHEMES, batch_sem  # noqa: E402
from mps_warp.analysis.validation import hydrostatic_heel_moment  # noqa: E402
from mps_warp.case import load_case  # noqa: E402
from mps_warp.physics.solver import Solver  # noqa: E402


def run(angle, ramp, end, scheme, extra):
    case = load_case(CASE, SCHEMES[scheme] + ["body[0].angle=0", "body[0].roll=prescribed", f"time.end={end}"] + extra)
    s = Solver(case, "cpu")
    b = s.bodies[0]
    target = math.radians(angle)

    def prescribed(t):
        tau = min(t / ramp, 1.0)
        return b.q0 + np.array([0.0, 0.0, target * 0.5 * (1.0 - math.cos(math.pi * tau))])

    b.prescribed = prescribed
    rows = []
    while s.time < end - 1e-9:
        info = s.step()
        rows.append((info.time, *info.bodies[0]))
    rows = np.array(rows)
    held = rows[:, 0] > end / 2
    g = b.geometry
    force, moment = hydrostatic_heel_moment(g.polygon, g.cog, target, 0.3, case.physics.density,
                                            abs(case.physics.gravity[1]))
    m = rows[held, 10]
    print(f"{scheme} {angle:g} deg (ramp {ramp:g} s): angle {math.degrees(rows[-1, 3]):.4f}; buoyancy "
          f"{rows[held, 8].mean():.2f} ({force:.2f}); moment {m.mean():+.4f} std {m.std():.4f} sem {batch_sem(m):.4f} "
          f"hydro {moment:+.4f} err {(m.mean() / moment - 1) * 100 if moment else float('nan'):+.2f} %", flush=True)
    return rows


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--angles", type=float, nargs="+", default=[1.0, 2.0])
    p.add_argument("--ramp", type=float, default=0.2)
    p.add_argument("--end", type=float, default=1.0)
    p.add_argument("--scheme", default="difference", choices=list(SCHEMES))
    p.add_argument("--set", action="append", default=[], dest="extra")
    p.add_argument("--save", default=None)
    a = p.parse_args(argv)
    for angle in a.angles:
        rows = run(angle, a.ramp, a.end, a.scheme, a.extra)
        if a.save:
            os.makedirs(a.save, exist_ok=True)
            np.save(os.path.join(a.save, f"ramp_{a.scheme}_{angle:g}.npy"), rows)


if __name__ == "__main__":
    main()
