"""Where a PPE solve's time goes: each launch of the multigrid V-cycle, the matvec, a dot product, the setup.

    python bench/profile_solve.py --case cases/wave_tank.toml --device cuda --steps 10
    python bench/profile_solve.py --case cases/wave_tank_coarse.toml --device cpu --steps 5

Runs the case for --steps steps (so the PPE is a real one), then times each piece on its own. On CUDA the PPE
assembly with the multigrid setup (launched, not captured) is also split into its GPU activities (wp.timing_begin):
the launched wall time minus their sum is the host's share (launches, the sort's temporary memory); so is a whole step
(launched plainly, the 30 largest activities). On CUDA a piece is
captured `--reps` times into one graph and the graph replayed, so a row is the piece's GPU time inside a graph
(what the captured solve pays), launch gaps included; on the CPU it is the piece launched `--reps` times.
"""

from __future__ import annotations

import argparse
import time

import warp as wp

from mps_warp.case import load_case
from mps_warp.physics.solver import Solver


def timed(fn, device, reps: int, rounds: int = 5) -> float:
    """Seconds per call of fn, the best of `rounds` rounds of `reps` calls."""
    if device.is_cuda:
        with wp.ScopedCapture(device=device) as capture:
            for _ in range(reps):
                fn()
        run = lambda: wp.capture_launch(capture.graph)  # noqa: E731
    else:
        def run():
            for _ in range(reps):
                fn()
    run()
    wp.synchronize_device(device)
    best = float("inf")
    for _ in range(rounds):
        t0 = time.perf_counter()
        run()
        wp.synchronize_device(device)
        best = min(best, time.perf_counter() - t0)
    return best / reps


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="cases/wave_tank.toml")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--reps", type=int, default=20)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    case = load_case(args.case, args.set)
    device = wp.get_device(args.device)
    solver = Solver(case, device)
    for _ in range(args.steps):
        info = solver.step()
    wp.synchronize_device(device)
    P = solver.pressure
    mg, cg = P.multigrid, P.cg
    print(f"{args.case}: {solver.particles.count:,} particles on {device.name}, step {info.step}, "
          f"{info.cg_iterations} CG iterations in the last solve")
    rows = []
    us = lambda s: 1e6 * s  # noqa: E731
    rows.append(("PPE matvec", us(timed(lambda: P.matvec(cg.p, cg.ap, cg.ap, P.dtype(1.0), P.dtype(0.0)), device,
                                        args.reps))))
    rows.append(("dot product (pair)", us(timed(lambda: cg.dot(cg.r, cg.z, cg.dots, 0, c=cg.r), device, args.reps))))
    rows.append(("dot product (single)", us(timed(lambda: cg.dot(cg.p, cg.ap, cg.dots, 4), device, args.reps))))
    if mg is not None:
        print("multigrid levels:", mg.describe())
        rows.append(("V-cycle (whole)", us(timed(lambda: mg.apply(cg.r, cg.z), device, args.reps))))
        for k, command in enumerate(mg._commands):
            rows.append((f"  {k:2d} {command.kernel.key}", us(timed(command.launch, device, args.reps))))
        t0 = time.perf_counter()
        for _ in range(5):
            solver.pressure_assembly(0.0)
        wp.synchronize_device(device)
        rows.append(("assembly + multigrid setup (launched)", us((time.perf_counter() - t0) / 5)))
        if device.is_cuda:  # its GPU activities (kernels, memsets, copies), each summed over the 5 assemblies
            wp.timing_begin(cuda_filter=wp.TIMING_ALL)
            for _ in range(5):
                solver.pressure_assembly(0.0)
            activities: dict[str, float] = {}
            for r in wp.timing_end():
                activities[r.name] = activities.get(r.name, 0.0) + r.elapsed / 5  # ms per assembly
            for name, ms in sorted(activities.items(), key=lambda item: -item[1]):
                rows.append((f"  setup on the GPU: {name}", 1e3 * ms))
            rows.append(("  setup on the GPU, all activities", 1e3 * sum(activities.values())))
    if device.is_cuda:  # the whole step's GPU activities, launched plainly (a graph's kernels are not timed)
        solver.capture = False
        solver.step()
        wp.synchronize_device(device)
        wp.timing_begin(cuda_filter=wp.TIMING_ALL)
        steps = 3
        for _ in range(steps):
            solver.step()
        activities: dict[str, list] = {}
        for r in wp.timing_end():
            entry = activities.setdefault(r.name, [0.0, 0])
            entry[0] += r.elapsed / steps
            entry[1] += 1
        total = sum(ms for ms, _ in activities.values())
        for name, (ms, n) in sorted(activities.items(), key=lambda item: -item[1][0])[:30]:
            rows.append((f"  step on the GPU: {name} ({n / steps:.0f} a step)", 1e3 * ms))
        rows.append((f"  step on the GPU, all {sum(n for _, n in activities.values()) / steps:.0f} activities a step",
                     1e3 * total))
    for name, value in rows:
        print(f"| {name} | {value:9.1f} us |")
    if mg is not None:
        cg_iter = rows[0][1] + rows[1][1] + rows[2][1] + rows[3][1]
        print(f"one multigrid CG iteration is about {cg_iter:.1f} us (matvec + a pair and a single dot + V-cycle, "
              "plus 3 small "
              "kernels)")


if __name__ == "__main__":
    main()
