"""Issue 5's accuracy check of the launch policy: the same case stepped with the whole step captured in CUDA graphs
and with plain launches (no capture at all), side by side in one process; prints the largest differences of the
fields, the gauges and the bodies after each block of steps, and the time per step of each.

    python bench/capture_check.py --case cases/rolling_box.toml --device cuda --steps 2000 --every 500
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import warp as wp

import mps_warp  # noqa: F401
import mps_warp.physics.pressure
from mps_warp.case import load_case
from mps_warp.physics.solver import Solver

FIELDS = ("x", "v", "p")


def block(solver, steps: int):
    wp.synchronize_device(solver.device)
    t0 = time.perf_counter()
    infos = [solver.step() for _ in range(steps)]
    wp.synchronize_device(solver.device)
    return infos, (time.perf_counter() - t0) / steps


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--case", required=True)
    p.add_argument("--device", default="cuda")
    p.add_argument("--set", dest="overrides", action="append", default=[])
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--every", type=int, default=250)
    args = p.parse_args(argv)
    case = load_case(args.case, args.overrides)
    captured = Solver(case, args.device)
    plain = Solver(case, args.device)
    plain.capture = False
    print(f"| step | max dx [m] | max dv [m/s] | max dp [Pa] | gauges | bodies | ms/step captured | ms/step plain |")
    print("|---|---|---|---|---|---|---|---|")
    done = 0
    while done < args.steps:
        n = min(args.every, args.steps - done)
        a, ta = block(captured, n)
        b, tb = block(plain, n)
        done += n
        diff = {f: float(np.abs(getattr(captured.state, f).numpy() - getattr(plain.state, f).numpy()).max())
                for f in FIELDS}
        gauges = max((float(np.nanmax(np.abs(np.subtract(i.gauges, j.gauges)))) for i, j in zip(a, b) if i.gauges),
                     default=0.0)
        bodies = max((float(np.abs(np.subtract(i.bodies, j.bodies)).max()) for i, j in zip(a, b) if i.bodies),
                     default=0.0)
        print(f"| {done} | {diff['x']:.3g} | {diff['v']:.3g} | {diff['p']:.3g} | {gauges:.3g} | {bodies:.3g} | "
              f"{ta * 1e3:.2f} | {tb * 1e3:.2f} |", flush=True)
    print(f"captured graph: {captured.runner.graph.graph is not None}; warnings: {captured.runner.graph.warnings or 'none'}")


if __name__ == "__main__":
    main()
