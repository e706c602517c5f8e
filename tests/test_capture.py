"""Launch policy of the step: the CUDA graph of the whole step gives the plain launches' results bit for bit, and a
step whose neighbour list outgrew its capacity is taken again, with a larger list, to the same results."""

import os

import numpy as np

from support import CASES
from mps_warp.case import load_case
from mps_warp.physics.neighbours import column_array
from mps_warp.physics.solver import Solver
import warp as wp

# The paper's rolling box at a coarse spacing: a wavemaker, a free body, gauges, shifting and collisions, so
# every kind of stage (host-fed and capturable) runs.
ROLLING = os.path.join(CASES, "rolling_box.toml")
COARSE = ["particles.spacing=0.025", "time.dt=0.002"]
FIELDS = ("x", "v", "p", "n", "surface")


def _run(solver, steps):
    infos = [solver.step() for _ in range(steps)]
    fields = {name: getattr(solver.state, name).numpy() for name in FIELDS}
    rows = [(i.cg_iterations, i.cg_residual, i.max_velocity, i.surface_count, i.gauges, i.bodies) for i in infos]
    return fields, rows


def _assert_same(a, b):
    fa, ra = a
    fb, rb = b
    for name in FIELDS:
        np.testing.assert_array_equal(fa[name], fb[name], err_msg=name)
    assert ra == rb


def test_outgrown_neighbour_list_retakes_the_step(device):
    case = load_case(ROLLING, COARSE)
    plain = Solver(case, device)
    small = Solver(case, device)
    small.nlist.neighbours = column_array(4 + 1, small.state.count, wp.int32, small.device)  # 4 (+ spare): far too few
    _assert_same(_run(plain, 6), _run(small, 6))
    assert small.nlist.grown == 1 and plain.nlist.grown == 0
    assert small.nlist.capacity >= small.nlist.count.numpy().max()


def test_cuda_captured_step_matches_plain_launches(cuda_device):
    """The two solvers take turns, 4 steps each: the plain one's cell-list builds in between leave the captured one's
    graph valid (each list is its own device arrays, kernels/neighbours.py), and it matches bit for bit."""
    case = load_case(ROLLING, COARSE)
    captured = Solver(case, cuda_device)
    plain = Solver(case, cuda_device)
    plain.capture = False
    assert captured.capture
    a, b = ({}, []), ({}, [])
    for _ in range(3):
        fields, rows = _run(captured, 4)
        a = (fields, a[1] + rows)
        fields, rows = _run(plain, 4)
        b = (fields, b[1] + rows)
    _assert_same(a, b)
    assert not captured.warnings
    # one graph a step: the paddle's and the body's per-step values come through mps_warp/upload.py
    assert captured.runner.graph.graph is not None and plain.runner.graph.graph is None
