"""Particle shifting (kernels/shifting.py) on a square lattice: none on the lattice, away from a crowded
neighbour, tangential only at the free surface, bounded; and the stage runs only when a case asks for it."""

import numpy as np
import warp as wp

from support import lattice_block
from mps_warp.kernels import shifting as shk
from mps_warp.scene.lattice import LatticeConstants
from mps_warp.kernels.shifting import Shifting
from mps_warp.physics.neighbours import NeighbourList
from mps_warp.physics.schemes import support

L0 = 0.01
NX = NY = 14
RE = 3.1
DT = 1.0e-3


def shift_of(device, x, v, surface=None, strength=2.0 * L0, near_surface=0.0, max_shift=0.05 * L0,
             minimum_speed=0.0):
    lat = LatticeConstants.compute(2, L0, RE * L0, RE * L0, (RE + 0.5) * L0)
    nl = NeighbourList(len(x), (RE + 0.5) * L0, 120, x.min(0) - L0, x.max(0) + L0, device)
    xa = wp.array(x.astype(np.float32), dtype=wp.vec3, device=device)
    nl.build(xa)
    va = wp.array(v.astype(np.float32), dtype=wp.vec3, device=device)
    kind = wp.zeros(len(x), dtype=wp.int32, device=device)
    flags = wp.array(np.zeros(len(x), np.int32) if surface is None else surface.astype(np.int32), dtype=wp.int32,
                     device=device)
    n = wp.full(len(x), lat.n0, dtype=float, device=device)
    out = wp.zeros(len(x), dtype=wp.vec3, device=device)
    params = Shifting()
    params.strength, params.near_surface = strength, near_surface * lat.n0
    params.max_shift, params.minimum_speed = max_shift, minimum_speed
    clock = wp.array([[DT, 0.0, 0.0], [0.0, -9.81, 0.0]], dtype=wp.vec3, device=device)  # (dt, 0, 0), gravity
    wp.launch(shk.shifting_displacement, len(x), inputs=[nl.view(xa, kind), va, flags, n,
                                                          support(lat.re_density, 0, lat.surface_coefficient), params,
                                                          clock, 0], outputs=[out], device=device)
    return out.numpy().astype(float)


def middle(x):
    return int(np.argmin(np.linalg.norm(x[:, :2] - x[:, :2].mean(0), axis=1)))


def test_no_shift_on_the_lattice_and_none_without_motion(device):
    x = lattice_block(NX, NY, L0)
    v = np.tile([0.3, -0.2, 0.0], (len(x), 1))
    dr = shift_of(device, x, v)
    inside = ((x[:, :2] > 4 * L0) & (x[:, :2] < (NX - 4) * L0)).all(axis=1)
    assert np.abs(dr[inside]).max() < 1e-6 * L0
    x[middle(x), 0] += 0.2 * L0
    assert np.abs(shift_of(device, x, np.zeros_like(x))).max() == 0.0  # still particles are not moved


def test_minimum_speed_shifts_still_water(device):
    x = lattice_block(NX, NY, L0)
    i = middle(x)
    x[i, 0] += 0.2 * L0
    still = shift_of(device, x, np.zeros_like(x), max_shift=1.0, minimum_speed=0.5)
    moving = shift_of(device, x, np.tile([0.0, 0.5, 0.0], (len(x), 1)), max_shift=1.0)
    assert still[i, 0] < 0.0
    np.testing.assert_allclose(still[i], moving[i], rtol=1e-5, atol=1e-12)  # as if it moved at 0.5 m/s
    faster = shift_of(device, x, np.tile([0.0, 1.0, 0.0], (len(x), 1)), max_shift=1.0, minimum_speed=0.5)
    np.testing.assert_allclose(faster[i], 2.0 * moving[i], rtol=1e-5, atol=1e-12)  # a floor, not a constant


def test_shift_away_from_a_crowded_neighbour(device):
    x = lattice_block(NX, NY, L0)
    i = middle(x)
    x[i, 0] += 0.2 * L0  # closer to its right-hand neighbour
    v = np.tile([0.0, 0.5, 0.0], (len(x), 1))
    dr = shift_of(device, x, v, max_shift=1.0)
    assert dr[i, 0] < 0.0 and abs(dr[i, 1]) < 1e-3 * abs(dr[i, 0])
    # proportional to the speed
    dr2 = shift_of(device, x, 2.0 * v, max_shift=1.0)
    np.testing.assert_allclose(dr2[i], 2.0 * dr[i], rtol=1e-5, atol=1e-12)


def test_tangential_only_at_the_surface_and_bounded(device):
    x = lattice_block(NX, NY, L0)
    top = np.isclose(x[:, 1], x[:, 1].max())
    i = int(np.flatnonzero(top & np.isclose(x[:, 0], x[:, 0].min() + 7 * L0))[0])
    x[i, 0] += 0.2 * L0
    v = np.tile([0.0, 0.5, 0.0], (len(x), 1))
    free = shift_of(device, x, v, max_shift=1.0)  # not flagged: the missing neighbours above send it up
    assert free[i, 1] > 0.0  # away from the water: what the surface rule prevents
    dr = shift_of(device, x, v, surface=top, max_shift=1.0)
    # what is left is the part along the surface (its normal nearly vertical, tilted by the displaced particle):
    # most of the free shift's horizontal part, and a small vertical part that does not point out of the water
    assert dr[i, 0] < 0.5 * free[i, 0] < 0.0
    assert -0.3 * abs(dr[i, 0]) < dr[i, 1] <= 1e-9 * L0
    bounded = shift_of(device, x, 100.0 * v, surface=top, max_shift=0.05 * L0)
    assert np.linalg.norm(bounded, axis=1).max() <= 0.05 * L0 * (1 + 1e-5)
