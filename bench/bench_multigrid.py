"""CG iterations and time per pressure solve, Jacobi against multigrid, for still-water tanks of several depths.

    python bench/bench_multigrid.py --device cpu --depths 40,100,225 --steps 10
    python bench/bench_multigrid.py --device cuda --depths 225 --columns 1375 --steps 30   # the paper's scale

Each tank is still water `depth` rows deep at 0.01 m in a tank 1.2 depth high and `columns` wide (default:
as wide as deep, at least 40). Both runs step the same case through the Solver; per step the PPE assembly
(with the multigrid setup), the solve and the whole step are timed, with a device synchronisation around
each (StageTimer). `--case` adds whole-step timings of a case file (the CPU target cases/hydrostatic.toml).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import warp as wp

import mps_warp
from mps_warp.case import load_case, parse_case
from mps_warp.physics.solver import Solver
from stage_timing import StageTimer, instrumented

TANK = """
[particles]
spacing = 0.01
[time]
end = 100.0
dt = 0.001
velocity_scale = 1.0
[tank]
width = {w:.2f}
height = {h:.2f}
[[fluid]]
x = [0.0, {w:.2f}]
y = [0.0, {d:.2f}]
[ppe]
preconditioner = "{pre}"
[output]
vtk = false
"""


def run(case, device, steps: int, warmup: int) -> dict:
    s = Solver(case, device)
    for _ in range(warmup):
        s.step()
    timer = StageTimer()
    iterations = []
    wp.synchronize_device(s.device)
    t0 = time.perf_counter()
    with instrumented(s, timer):
        for _ in range(steps):
            iterations.append(s.step().cg_iterations)
    wp.synchronize_device(s.device)
    total = time.perf_counter() - t0
    sec = timer.seconds
    return {"particles": s.state.count, "it": float(np.mean(iterations)), "it_max": int(max(iterations)),
            "solve_ms": 1e3 * sec["pressure_solve"] / steps, "assembly_ms": 1e3 * sec["pressure_assembly"] / steps,
            "step_ms": 1e3 * total / steps,
            "levels": s.pressure.multigrid.describe() if s.pressure.multigrid is not None else ""}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--device", default="cpu")
    p.add_argument("--depths", default="40,100,225", help="water depths in rows, comma separated")
    p.add_argument("--columns", type=int, default=None, help="tank width in columns (default: max(40, depth))")
    p.add_argument("--steps", type=int, default=10)
    p.add_argument("--warmup", type=int, default=3)
    p.add_argument("--case", default=None, help="also time this case file, both preconditioners")
    args = p.parse_args(argv)
    wp.config.log_level = wp.LOG_WARNING
    device = wp.get_device(args.device)
    name = device.name if device.is_cuda else "CPU (1 thread)"
    print(f"device: {name}, warp {wp.__version__}; times per step, averaged over {args.steps} steps after "
          f"{args.warmup}")
    print("| depth (rows) | columns | particles | preconditioner | CG it/step (max) | solve ms | assembly (+setup) ms "
          "| step ms |")
    print("|---|---|---|---|---|---|---|---|")
    runs = []
    if args.case:
        for pre in ("jacobi", "multigrid"):
            case = load_case(args.case, [f'ppe.preconditioner="{pre}"'])
            runs.append((args.case, "", pre, case))
    for depth in (int(d) for d in args.depths.split(",")):
        cols = args.columns or max(40, depth)
        for pre in ("jacobi", "multigrid"):
            text = TANK.format(w=cols * 0.01, h=1.2 * depth * 0.01, d=depth * 0.01, pre=pre)
            runs.append((str(depth), str(cols), pre, parse_case(text)))
    for depth, cols, pre, case in runs:
        r = run(case, device, args.steps, args.warmup)
        print(f"| {depth} | {cols} | {r['particles']:,} | {pre} | {r['it']:.1f} ({r['it_max']}) | {r['solve_ms']:.1f} "
              f"| {r['assembly_ms']:.2f} | {r['step_ms']:.1f} |", flush=True)
        if r["levels"]:
            print(f"<!-- levels: {r['levels']} -->", flush=True)


if __name__ == "__main__":
    main()
