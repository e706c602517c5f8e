"""Reordering the particles in memory by grid cell (Solver.reorder, kernels/reorder.py): every per-particle array
moves with the particles, the indices that point at particles (dummy parents, body particle lists) follow, and a
reordered run is the same run as one never reordered, up to the round-off of a changed summation order."""

import math

import numpy as np
import pytest
import warp as wp

from support import CASES
from mps_warp.case import load_case
from mps_warp.scene.particles import PISTON
from mps_warp.physics.solver import Solver

# The paper's rolling box at a coarse spacing: a wavemaker (moving wall particles with their rest positions), a
# beach, a body (its particle list) and dummies (their parents) in one case.
OVERRIDES = ["particles.spacing=0.02", "time.dt=0.0009", "output.vtk=false"]


def solver(device, every):
    return Solver(load_case(f"{CASES}/rolling_box.toml", OVERRIDES + [f"particles.reorder_every={every}"]), device)


def test_reorder_sorts_by_cell_and_every_array_follows(device):
    s = solver(device, 0)
    p = s.particles
    rng = np.random.default_rng(3)
    s.apply_permutation(wp.array(rng.permutation(p.count).astype(np.int32), dtype=wp.int32, device=s.device))
    s.reorder()
    st = s.state
    ids = st.id.numpy()
    assert np.array_equal(np.sort(ids), np.arange(p.count))
    x = st.x.numpy()
    # sorted by cell, column by column (cells of the neighbour list's radius)
    h = s.nlist.radius
    ny = math.ceil((p.upper[1] - p.lower[1]) / h)
    cell = np.floor((x[:, 0] - p.lower[0]) / h).astype(int) * ny + np.floor((x[:, 1] - p.lower[1]) / h).astype(int)
    assert np.all(np.diff(cell) >= 0)
    # each slot holds its particle's own data
    np.testing.assert_array_equal(x, p.x.astype(np.float32)[ids])
    np.testing.assert_array_equal(st.kind.numpy(), p.kind[ids])
    parent = st.parent.numpy()
    has = parent >= 0
    assert has.any() and np.array_equal(ids[parent[has]], p.parent[ids[has]])
    assert np.array_equal(s.walls.group.numpy(), p.group[ids]) and (p.group[ids] == PISTON).any()
    np.testing.assert_array_equal(s.walls.rest.numpy(), p.x.astype(np.float32)[ids])
    for b, index in zip(s.bodies, p.body_index):
        assert np.array_equal(ids[b.index.numpy()], index)
    # neighbours now sit close in memory: the mean |j - i| over the neighbour list falls
    s.neighbours(0.0)
    count, nbrs = s.nlist.count.numpy(), s.nlist.neighbours.numpy()
    spread = np.mean([np.abs(nbrs[:count[i], i] - i).mean() for i in range(0, p.count, 5) if count[i]])
    assert spread < 0.05 * p.count


def test_a_reordered_run_is_the_same_run(device):
    plain, sorted_ = solver(device, 0), solver(device, 7)
    for _ in range(45):
        a, b = plain.step(), sorted_.step()
    assert not np.array_equal(sorted_.state.id.numpy(), np.arange(sorted_.state.count))  # it did reorder
    xa = plain.state.x.numpy()
    xb = sorted_.initial_order(sorted_.state.x.numpy())
    pa = plain.state.p.numpy()
    pb = sorted_.initial_order(sorted_.state.p.numpy())
    l0 = plain.case.spacing
    dx = np.abs(xa - xb).max() / l0
    dp = np.abs(pa - pb).max() / np.abs(pa).max()
    print(f"\nreordered against plain on {device}, 45 steps: positions {dx:.2e} l0, pressure {dp:.2e} of the largest")
    assert dx < TOLERANCE["x"] and dp < TOLERANCE["p"]
    assert a.cg_iterations == pytest.approx(b.cg_iterations, abs=2)
    ba, bb = plain.bodies[0], sorted_.bodies[0]
    assert bb.q[2] == pytest.approx(ba.q[2], abs=1e-6) and bb.u[2] == pytest.approx(ba.u[2], abs=1e-4)
    assert b.gauges[0] == pytest.approx(a.gauges[0], abs=1e-3 * l0)


# Measured (CPU, 2026-12-16): 2.4e-5 l0 and 5.3e-6 of the largest pressure after 45 steps with 6 reorders; a slot
# given another particle's data would be off by a spacing or more.
TOLERANCE = {"x": 5e-4, "p": 1e-4}
