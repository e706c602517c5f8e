"""Time the MPS step and its stages on one device, for still-water tanks of a given size.

    python bench/bench_step.py --device cpu --sizes 2000 --steps 200
    python bench/bench_step.py --device cuda --sizes 25000,200000 --steps 200 --table bench/results.md

The step is run with the launch policy of the solver (on CUDA: the whole step captured, bench/NOTES.md).
Each size is still water 0.5 m deep at 0.01 m spacing in a tank as long as the size asks. The
total time per step is measured with no synchronisation inside the step; a second pass with a device
synchronisation around every stage gives the split by stage (which costs a little extra on CUDA).
`--case` times a case file as shipped instead (the CPU target: cases/hydrostatic.toml for 1,000 steps).
"""

from __future__ import annotations

import argparse
import datetime
import math
import shutil
import tempfile
import time

import numpy as np
import warp as wp

import mps_warp
from mps_warp.case import load_case, parse_case
from mps_warp.physics.solver import Solver
from stage_timing import StageTimer, instrumented

TANK = """
[case]
name = "bench_{n}"
[particles]
spacing = 0.01
[time]
end = 100.0
dt = 0.001
velocity_scale = 1.0
[tank]
width = {w}
height = {h}
[[fluid]]
x = [0.0, {w}]
y = [0.0, {d}]
[output]
vtk = false
"""

GROUPS = {  # stage -> column of the table
    "neighbours": "neighbours",
    "density": "density+surface", "surface": "density+surface",
    "pressure_assembly": "PPE assembly", "divergence": "PPE assembly",
    "pressure_solve": "CG",
    "bodies": "body", "body_forces": "body",
}
COLUMNS = ["neighbours", "density+surface", "PPE assembly", "CG", "rest"]
EXTRA = ["body", "output"]  # columns added on 2026-12-16, at the end of the table's rows
# Memory-bandwidth floor (bench/NOTES.md): streaming-read bandwidth assumed for an H100 (HBM3).
BANDWIDTH = {"H100": 3.0e12, "H200": 4.3e12}
NEIGHBOUR_PASSES = 8  # list build + density, surface, divergence, viscosity, assembly, gradient (and one spare)


def floor_ms(solver, iterations: float, name: str) -> float | None:
    """Bytes a step must move at least, over the card's bandwidth: per CG iteration the matvec (int32 index +
    weight per unknown neighbour, gathered x, diag, output), three dot products and the vector updates; per
    step the neighbour passes (int32 index per entry, positions gathered from cache)."""
    bandwidth = next((b for card, b in BANDWIDTH.items() if card in name), None)
    if bandwidth is None:
        return None
    n = solver.state.count
    w = 8 if solver.pressure.dtype == wp.float64 else 4
    k_ppe = float(solver.pressure.row_count.numpy().mean())
    k_list = float(solver.nlist.count.numpy().mean())
    per_iteration = n * (k_ppe * (4 + w) + 3 * w) + 3 * 2 * w * n + 12 * w * n
    per_step = NEIGHBOUR_PASSES * n * (4 * k_list + 16)
    return (iterations * per_iteration + per_step) / bandwidth * 1e3


def tank_case(fluid_particles: int):
    """A 0.5 m deep tank (50 rows at 0.01 m), as long as the particle count asks."""
    columns = max(10, int(round(fluid_particles / 50)))
    w = columns * 0.01
    return parse_case(TANK.format(n=fluid_particles, w=f"{w:.2f}", h="0.60", d="0.50"))


def measure(case, device, steps: int, warmup: int, capture: bool = True):
    s = Solver(case, device, capture=capture)
    for _ in range(warmup):
        s.step()
    wp.synchronize_device(s.device)
    t0 = time.perf_counter()
    iterations = 0
    for _ in range(steps):
        iterations += s.step().cg_iterations
    wp.synchronize_device(s.device)
    total = (time.perf_counter() - t0) / steps
    timer = StageTimer()
    with instrumented(s, timer):
        for _ in range(steps):
            s.step()
    split = {c: 0.0 for c in COLUMNS + EXTRA}
    for name, seconds in timer.seconds.items():
        split[GROUPS.get(name, "rest")] += seconds / steps
    split["output"] = output_per_step(s, case)
    return s, total, split, iterations / steps


def graphs_only_ms(s, steps: int) -> float | None:
    """Milliseconds per step of the step's captured graphs replayed back to back, with none of the host's work
    between them (the uncaptured stages, the read-back and its synchronisation, the body's kick): what the GPU
    takes for a step, so the full step's time minus this is the host's share. None without captured graphs."""
    graphs = [s.runner.graph.graph] if s.runner.graph.graph is not None else []
    if not graphs:
        return None
    for g in graphs:
        wp.capture_launch(g)
    wp.synchronize_device(s.device)
    t0 = time.perf_counter()
    for _ in range(steps):
        for g in graphs:
            wp.capture_launch(g)
    wp.synchronize_device(s.device)
    return (time.perf_counter() - t0) / steps * 1e3


def launch_host_us(s, repeats: int = 20) -> float | None:
    """Microseconds the host spends in one wp.capture_launch of the step's graph(s) with the device idle (the
    median of `repeats`): the part of a launch on the run's critical path, since the host waits for each step's
    read-back before it launches the next."""
    graphs = [s.runner.graph.graph] if s.runner.graph.graph is not None else []
    if not graphs:
        return None
    times = []
    for _ in range(repeats):
        wp.synchronize_device(s.device)
        t0 = time.perf_counter()
        for g in graphs:
            wp.capture_launch(g)
        times.append(time.perf_counter() - t0)
    wp.synchronize_device(s.device)
    return float(np.median(times)) * 1e6


def output_per_step(s, case, frames: int = 3) -> float:
    """Seconds per step the run's output costs the stepping thread at the case's frame rate: a frame (device copy,
    results.h5, body snapshots; VTK, where pyvista is installed, goes to a worker thread) spread over the steps
    between frames, plus a step's row of results.h5."""
    from mps_warp.io.output import RunOutput, pyvista_or_none

    folder = tempfile.mkdtemp(prefix="bench_output_")
    try:
        if case.output.vtk and pyvista_or_none() is None:
            case.output.vtk = False
        out = RunOutput(folder, s, str(s.device))
        frame = float("inf")
        rows = 0.0
        for _ in range(frames):
            info = s.step()
            t0 = time.perf_counter()
            out.record_step(info)  # kept in memory, written with the next frame
            rows = time.perf_counter() - t0
            t0 = time.perf_counter()
            out.write_frame()
            frame = min(frame, time.perf_counter() - t0)
            out.wait_for_frames()  # outside the timing: in a run the writer has the steps between frames
        out.close("complete")
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    steps_per_frame = max(1.0, case.output.frame_interval / case.time.dt)
    return frame / steps_per_frame + rows


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--device", default="cpu")
    p.add_argument("--sizes", default="2000", help="fluid particle counts, comma separated")
    p.add_argument("--case", default=None, help="time this case file as shipped instead of tanks")
    p.add_argument("--set", dest="overrides", action="append", default=[])
    p.add_argument("--steps", type=int, default=100)
    p.add_argument("--warmup", type=int, default=20)
    p.add_argument("--table", default=None, help="append the rows to this Markdown table")
    p.add_argument("--no-capture", action="store_true", help="run the CUDA step as plain launches (no graph)")
    args = p.parse_args(argv)
    device = wp.get_device(args.device)
    name = device.name if device.is_cuda else "CPU (1 thread)"
    long_run = ["time.end=1e6"]  # never reach the end time while timing
    cases = [load_case(args.case, args.overrides + long_run)] if args.case else [tank_case(int(n)) for n in args.sizes.split(",")]
    rows = []
    for case in cases:
        solver, total, split, its = measure(case, device, args.steps, args.warmup, capture=not args.no_capture)
        count = solver.particles.count
        label = case.case.name
        if device.is_cuda:
            label += " (captured step)" if solver.capture else " (no capture)"
        floor = floor_ms(solver, its, name)
        ratio = "n/a" if floor is None else f"{total * 1e3 / floor:.1f}"
        row = (f"| {datetime.date.today()} | {name} | warp {wp.config.version} | {label} | {count:,} | {args.steps} | "
               f"{total * 1e3:.3f} | " + " | ".join(f"{split[c] * 1e3:.3f}" for c in COLUMNS) +
               f" | {its:.1f} | {count / total:,.0f} | {ratio} | " +
               " | ".join(f"{split[c] * 1e3:.3f}" for c in EXTRA) + " |")
        print(row, flush=True)
        rows.append(row)
        gpu = graphs_only_ms(solver, args.steps)
        if gpu is not None:
            print(f"{label}: the step's captured graph replayed back to back: {gpu:.3f} ms per "
                  f"step; the full step {total * 1e3:.3f} ms (host share {100 * (1 - gpu / (total * 1e3)):.0f} %)",
                  flush=True)
            print(f"{label}: the host's time in one launch of the step's graphs, the device idle: "
                  f"{launch_host_us(solver):.1f} us", flush=True)
    if args.table:
        with open(args.table, "a") as f:
            f.write("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
