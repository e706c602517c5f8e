"""What sorting the particles in memory by cell buys (particles.reorder_every, kernels/reorder.py).

    python bench/bench_reorder.py [--device cpu] [--case cases/wave_tank_coarse.toml] [--after 1500] [--every 100]

Two solvers of the same case, one never reordered and one reordered every --every steps, advance side by side in
one process for --after steps (the memory order of the first decays as the particles move); then both are timed in
alternating blocks of --block steps, --rounds times, so that a noisy machine slows both alike. Prints the best
block of each in ms per step, at the start (after 5 steps) and after --after steps.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import warp as wp

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from mps_warp.case import load_case  # noqa: E402
from mps_warp.physics.solver import Solver  # noqa: E402


def block(s: Solver, steps: int) -> float:
    wp.synchronize_device(s.device)
    t0 = time.perf_counter()
    for _ in range(steps):
        s.step()
    wp.synchronize_device(s.device)
    return (time.perf_counter() - t0) / steps * 1e3


def compare(solvers: dict, steps: int, rounds: int) -> dict:
    best = {name: float("inf") for name in solvers}
    for _ in range(rounds):
        for name, s in solvers.items():
            best[name] = min(best[name], block(s, steps))
    return best


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--device", default="cpu")
    p.add_argument("--case", default=os.path.join(HERE, "..", "cases", "wave_tank_coarse.toml"))
    p.add_argument("--after", type=int, default=1500)
    p.add_argument("--every", type=int, default=100)
    p.add_argument("--block", type=int, default=10)
    p.add_argument("--rounds", type=int, default=3)
    a = p.parse_args(argv)
    solvers = {f"reorder_every={e}": Solver(load_case(a.case, ["output.vtk=false", f"particles.reorder_every={e}"]),
                                            a.device) for e in (0, a.every)}
    for s in solvers.values():
        for _ in range(5):
            s.step()
    start = compare(solvers, a.block, a.rounds)
    for s in solvers.values():
        while s.step_count < a.after:
            s.step()
    later = compare(solvers, a.block, a.rounds)
    device = wp.get_device(a.device)
    name = device.name if device.is_cuda else "CPU (1 thread)"
    for key in solvers:
        print(f"| {name} | {os.path.basename(a.case)} | {solvers[key].state.count:,} | {key} | {start[key]:.2f} | "
              f"{a.after} | {later[key]:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
