"""Per-stage timing of a solver's step for the benchmarks (not part of the package): each of the step's launches
(runtime/capture.py `StepGraph.launches`) wrapped by a hook, with the CUDA graph off while instrumented."""

from __future__ import annotations

import time
from contextlib import contextmanager

import warp as wp


class StageTimer:
    """hook(name, fn, dt, device): wall time per launch name, synchronising the device around each."""

    def __init__(self):
        self.seconds: dict[str, float] = {}

    def __call__(self, name, fn, dt, device):
        wp.synchronize_device(device)
        t0 = time.perf_counter()
        fn(dt)
        wp.synchronize_device(device)
        self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - t0


@contextmanager
def instrumented(solver, hook):
    """Within the block, solver.step() runs each launch as hook(name, fn, dt, device), as plain launches."""
    graph = solver.runner.graph
    launches, capture = graph.launches, solver.capture
    solver.capture = False

    def wrap(name, fn):
        return lambda dt: hook(name, fn, dt, solver.device)

    graph.launches = [(name, wrap(name, fn)) for name, fn in launches]
    try:
        yield
    finally:
        graph.launches = launches
        solver.capture = capture
