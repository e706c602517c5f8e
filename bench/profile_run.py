"""Where a run's wall time goes, step by step, with the run loop as `mps-warp run` drives it.

    python bench/profile_run.py cases/rolling_box.toml --device cuda --end 1.0
    python bench/profile_run.py cases/dam_break.toml --device cpu --end 0.02

bench_step.py times `Solver.step` in a tight loop at the start of a run; a real run also writes frames and
results.h5 rows, meets list builds as the water moves, and its host work sits between the device's steps. This
script runs `run_case` itself (output.vtk off: the GPU machine has no pyvista) with the host-side pieces of the loop
timed (wrappers on the solver's and the output's methods, nothing changed inside them) and prints milliseconds per
step for each (leaving out the first --skip steps: the first runs plainly and loads every kernel module, the second
captures the graph; their times are printed), plus the list's builds, the retaken steps and the CG iterations.
`wait` is the read-back's
synchronisation: the device's remaining work after the host has launched the step. Everything else is host time on
the run's critical path (the host waits for the step's diagnostics before it can prepare the next step).
"""

from __future__ import annotations

import argparse
import functools
import gc
import tempfile
import time

import h5py
import numpy as np
import warp as wp

from mps_warp.case import load_case
from mps_warp.io.output import RunOutput
from mps_warp.runtime.readback import Readback
from mps_warp.io.run import run_case
from mps_warp.physics.clock import Clock
from mps_warp.physics.solver import Solver
from mps_warp.runtime.capture import LastGood, StepGraph

PIECES = [  # (label, class, method)
    ("next_dt", Clock, "next_dt"),
    ("last-good bookkeeping", LastGood, "save_host"),
    ("prepare (paddle, bodies' drift)", Solver, "_prepare"),
    ("launch (graph or kernels)", StepGraph, "run"),
    ("  of which in wp.capture_launch", wp, "capture_launch"),
    ("read-back's copies queued", Readback, "enqueue"),
    ("wait (read-back's synchronisation)", Readback, "wait"),
    ("check + bodies' kick", Solver, "_finish"),
    ("record a step's row", RunOutput, "record_step"),
    ("write a frame", RunOutput, "write_frame"),
]


COUNTING = {"on": False}  # the pieces are summed only over the steps after the first --skip ones


def timed(seconds: dict, key: str, fn):
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            if COUNTING["on"]:
                seconds[key] = seconds.get(key, 0.0) + time.perf_counter() - t0
    return wrapper


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("case")
    p.add_argument("--device", default="cpu")
    p.add_argument("--end", type=float, default=1.0, help="simulated seconds (time.end)")
    p.add_argument("--set", dest="overrides", action="append", default=[])
    p.add_argument("--skip", type=int, default=10, help="steps left out of the pieces' means (the first runs plainly "
                   "and loads the kernels' modules, the second captures the graph)")
    args = p.parse_args(argv)
    case = load_case(args.case, args.overrides + [f"time.end={args.end}", "output.vtk=false"])
    seconds: dict = {}
    originals = []
    for _, cls, name in PIECES:
        fn = getattr(cls, name)
        originals.append((cls, name, fn))
        # _run_stages is also called inside fetch's step when a step is retaken: counted where it runs
        setattr(cls, name, timed(seconds, f"{cls.__name__}.{name}", fn))
    seen = {}
    original_begin, original_end = Solver.begin_step, Solver.end_step

    durations = []
    span = {}
    started_at = {}
    original_final = RunOutput.write_final_state

    def write_final_state(self):  # after the loop (and its last frame): the end of the span timed
        span["end"] = time.perf_counter()
        COUNTING["on"] = False
        return original_final(self)

    RunOutput.write_final_state = write_final_state

    # The run loop steps the solver in halves (begin_step queues the step, end_step waits for it and checks it):
    # a step's time is from the first half's start to the second half's end.
    def begin_step(self):
        seen["solver"] = self
        COUNTING["on"] = len(durations) >= args.skip
        t0 = time.perf_counter()
        started_at["t"] = t0
        if len(durations) == args.skip:
            span["start"] = t0
        return original_begin(self)

    def end_step(self):
        try:
            return original_end(self)
        finally:
            durations.append(time.perf_counter() - started_at["t"])
            if COUNTING["on"]:
                seconds["Solver.step"] = seconds.get("Solver.step", 0.0) + durations[-1]

    Solver.begin_step, Solver.end_step = begin_step, end_step
    collections = {0: [0, 0.0], 1: [0, 0.0], 2: [0, 0.0]}  # generation: [collections, seconds]
    started = {}

    def on_gc(phase, info):
        if phase == "start":
            started["t"] = time.perf_counter()
        else:
            entry = collections[info["generation"]]
            entry[0] += 1
            entry[1] += time.perf_counter() - started.pop("t", time.perf_counter())

    gc.callbacks.append(on_gc)
    try:
        with tempfile.TemporaryDirectory(prefix="profile_run_") as folder:
            summary = run_case(case, args.device, folder, progress=False, log=lambda *a: None)
            with h5py.File(f"{folder}/results.h5", "r") as f:
                iterations = np.asarray(f["steps/cg_iterations"])
    finally:
        gc.callbacks.remove(on_gc)
        Solver.begin_step, Solver.end_step = original_begin, original_end
        RunOutput.write_final_state = original_final
        for cls, name, fn in originals:
            setattr(cls, name, fn)
    COUNTING["on"] = False
    solver = seen["solver"]
    steps = summary.steps
    counted = steps - args.skip
    if counted < 10:
        raise SystemExit(f"--end {args.end} gives {steps} steps: too few after --skip {args.skip}")
    per = {k: v / counted * 1e3 for k, v in seconds.items()}
    steady = (span["end"] - span["start"]) / counted * 1e3
    device = wp.get_device(args.device)
    card = device.name if device.is_cuda else "CPU (1 thread)"
    print(f"{case.case.name} on {card}, warp {wp.config.version}: {solver.particles.count:,} particles, {steps:,} "
          f"steps to t = {summary.simulated_time:g} s in {summary.wall_time:.2f} s: "
          f"{summary.wall_time / steps * 1e3:.3f} ms a step")
    print(f"  CG iterations a step {iterations.mean():.2f}; the list built {int(solver.nlist.builds.numpy()[0])} "
          f"times; steps retaken {solver.retaken_steps}")
    print(f"  the first steps took {', '.join(f'{1e3 * d:.1f}' for d in durations[:3])} ms; after the first "
          f"{args.skip}: {steady:.3f} ms a step, split as follows")
    inside = 0.0
    for label, cls, name in PIECES:
        key = f"{cls.__name__}.{name}"
        if cls is not wp and cls is not RunOutput:
            inside += per.get(key, 0.0)
        print(f"  {label:<42} {per.get(key, 0.0):8.3f} ms a step")
    print(f"  {'rest of Solver.step':<42} {per['Solver.step'] - inside:8.3f} ms a step")
    loop = steady - per["Solver.step"] - per.get("RunOutput.record_step", 0.0) - per.get("RunOutput.write_frame", 0.0)
    print(f"  {'rest of the run loop':<42} {loop:8.3f} ms a step")
    print("  Python's garbage collector, inside the pieces above: " + "; ".join(
        f"generation {g}: {n} collections, {t / steps * 1e3:.3f} ms a step (all steps)"
        for g, (n, t) in collections.items()))


if __name__ == "__main__":
    main()
