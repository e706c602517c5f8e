"""MPS operators on a square lattice against exact fields: they must be exact in the interior."""

import os

import numpy as np
import pytest
import warp as wp

from support import lattice_block
from mps_warp.kernels import neighbours as nk
from mps_warp.kernels import operators as ok
from mps_warp.kernels.codes import CORRECTIONS, GRADIENTS
from mps_warp.scene.lattice import LatticeConstants
from mps_warp.kernels.operators import GradientScheme
from mps_warp.physics.neighbours import NeighbourList
from mps_warp.physics.schemes import support

L0 = 0.01
NX = NY = 16


def setup(device, re_n=2.1, re_l=4.0, re_g=3.0):
    """Three different radii, so that an operator given another's radius or n0 is not exact."""
    x = lattice_block(NX, NY, L0)
    lat = LatticeConstants.compute(2, L0, re_n * L0, re_l * L0, (re_l + 0.5) * L0, re_gradient=re_g * L0)
    nl = NeighbourList(len(x), (re_l + 0.5) * L0, 120, x.min(0) - L0, x.max(0) + L0, device)
    xa = wp.array(x.astype(np.float32), dtype=wp.vec3, device=device)
    nl.build(xa)
    kind = wp.zeros(len(x), dtype=wp.int32, device=device)  # all fluid
    # interior: a full neighbourhood at re_laplacian + skin
    margin = (re_l + 1) * L0
    interior = (x[:, 0] > margin) & (x[:, 0] < NX * L0 - margin) & (x[:, 1] > margin) & (x[:, 1] < NY * L0 - margin)
    assert interior.sum() > 4
    return x, xa, lat, nl, kind, interior


def gradient_support(lat):
    return support(lat.re_gradient, 0, lat.pressure_gradient_coefficient)


def scheme(form: int, corrected: int, dummies_have_pressure: int = 1, cap: float = 100.0) -> GradientScheme:
    s = GradientScheme()
    s.form, s.corrected, s.dummies_have_pressure, s.cap = form, corrected, dummies_have_pressure, cap
    return s


def test_neighbour_list_matches_brute_force(device):
    x, xa, lat, nl, kind, interior = setup(device)
    count = nl.count.numpy()
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    brute = ((d < nl.radius) & (d > 0)).sum(axis=1)
    np.testing.assert_array_equal(count, brute)
    nb = nl.neighbours.numpy()
    for i in (0, 37, 130):
        assert sorted(nb[: count[i], i].tolist()) == sorted(np.flatnonzero((d[i] < nl.radius) & (d[i] > 0)).tolist())


def test_neighbour_list_grows_when_full(device):
    x = lattice_block(10, 10, L0)
    nl = NeighbourList(len(x), 4.5 * L0, 3, x.min(0) - L0, x.max(0) + L0, device)
    nl.build(wp.array(x.astype(np.float32), dtype=wp.vec3, device=device))
    assert nl.grown == 1 and nl.capacity >= nl.count.numpy().max()


@pytest.mark.parametrize("weight_kind", [0, 1])
def test_number_density_is_n0_inside(device, weight_kind):
    x, xa, lat, nl, kind, interior = setup(device)
    if weight_kind == 1:
        lat = LatticeConstants.compute(2, L0, 2.1 * L0, 4.0 * L0, 4.5 * L0, "original")
    n = wp.zeros(len(x), dtype=float, device=device)
    wp.launch(nk.number_density, len(x), inputs=[nl.view(xa, kind), support(lat.re_density, weight_kind)],
              outputs=[n], device=device)
    n = n.numpy()
    np.testing.assert_allclose(n[interior], lat.n0, rtol=2e-6)
    corner = np.argmin(x[:, 0] + x[:, 1])
    assert n[corner] < 0.5 * lat.n0


@pytest.mark.parametrize("form", ["symmetric", "minimum", "symmetric_relative", "capped", "difference"])
def test_gradient_of_linear_field_is_exact(device, form):
    x, xa, lat, nl, kind, interior = setup(device)
    a, b, c = 3.0e3, -7.0e3, 5.0e2
    p = wp.array((a * x[:, 0] + b * x[:, 1] + c).astype(np.float32), dtype=float, device=device)
    grad = wp.zeros(len(x), dtype=wp.vec3, device=device)
    flags = wp.zeros(len(x), dtype=wp.int32, device=device)
    code = GRADIENTS[form]
    wp.launch(ok.pressure_gradient, len(x), inputs=[nl.view(xa, kind), p, flags, gradient_support(lat),
                                                    scheme(code, CORRECTIONS["none"])], outputs=[grad], device=device)
    g = grad.numpy()[interior]
    np.testing.assert_allclose(g[:, 0], a, rtol=2e-4)
    np.testing.assert_allclose(g[:, 1], b, rtol=2e-4)
    assert np.abs(g[:, 2]).max() == 0.0


@pytest.mark.parametrize("correction", ["none", "surface", "all"])
def test_gradient_at_the_free_surface(device, correction):
    """A hydrostatic field that is zero on the top row, P = -b (y - y_top): at the top row (flagged surface, half its
    support missing) the paper's gradient gives about half of it; the first-order correction gives it exactly,
    'surface' there only, so that the interior keeps the symmetric form's value."""
    x, xa, lat, nl, kind, interior = setup(device)
    top = np.isclose(x[:, 1], x[:, 1].max())
    middle = (x[:, 0] > 4 * L0) & (x[:, 0] < (NX - 4) * L0)  # away from the side edges
    b = 9.81e3
    p = wp.array((-b * (x[:, 1] - x[:, 1].max())).astype(np.float32), dtype=float, device=device)
    flags = wp.array(top.astype(np.int32), dtype=wp.int32, device=device)
    grad = wp.zeros(len(x), dtype=wp.vec3, device=device)
    code = CORRECTIONS[correction]
    wp.launch(ok.pressure_gradient, len(x), inputs=[nl.view(xa, kind), p, flags, gradient_support(lat),
                                                    scheme(GRADIENTS["symmetric"], code)], outputs=[grad],
              device=device)
    g = grad.numpy()
    surface_y = g[top & middle, 1] / -b
    if correction == "none":
        assert np.all((surface_y > 0.4) & (surface_y < 0.7))
    else:
        np.testing.assert_allclose(surface_y, 1.0, rtol=1e-4)
        np.testing.assert_allclose(g[top & middle, 0], 0.0, atol=1e-4 * b)
    np.testing.assert_allclose(g[interior, 1], -b, rtol=2e-4)  # exact inside with or without the correction


def test_laplacian_of_quadratic_is_exact(device):
    x, xa, lat, nl, kind, interior = setup(device)
    xc = x - x.mean(0)  # keep float32 rounding small
    phi = wp.array((xc[:, 0] ** 2 + 3 * xc[:, 1] ** 2 + xc[:, 0]).astype(np.float32), dtype=float, device=device)
    lap = wp.zeros(len(x), dtype=float, device=device)
    wp.launch(ok.scalar_laplacian, len(x), inputs=[nl.view(xa, kind), phi,
                                                   support(lat.re_laplacian, 0, lat.laplacian_coefficient)],
              outputs=[lap], device=device)
    np.testing.assert_allclose(lap.numpy()[interior], 2.0 + 6.0, rtol=2e-3)


def test_divergence_of_linear_velocity_is_exact(device):
    x, xa, lat, nl, kind, interior = setup(device)
    v = np.zeros_like(x)
    v[:, 0] = 2.0 * x[:, 0] + 1.0 * x[:, 1]
    v[:, 1] = -0.5 * x[:, 1] + 4.0 * x[:, 0]
    va = wp.array(v.astype(np.float32), dtype=wp.vec3, device=device)
    div = wp.zeros(len(x), dtype=float, device=device)
    wp.launch(ok.velocity_divergence, len(x), inputs=[nl.view(xa, kind), va, gradient_support(lat)], outputs=[div],
              device=device)
    np.testing.assert_allclose(div.numpy()[interior], 1.5, rtol=2e-4)


def test_viscous_term_of_quadratic_velocity(device):
    x, xa, lat, nl, kind, interior = setup(device)
    xc = x - x.mean(0)
    v = np.zeros_like(x)
    v[:, 0] = xc[:, 1] ** 2  # lap = 2
    v[:, 1] = xc[:, 0] ** 2 - xc[:, 1] ** 2  # lap = 0
    va = wp.array(v.astype(np.float32), dtype=wp.vec3, device=device)
    acc = wp.zeros(len(x), dtype=wp.vec3, device=device)
    nu = 1.0e-3
    wp.launch(ok.viscous_acceleration, len(x), inputs=[nl.view(xa, kind), va,
                                                       support(lat.re_laplacian, 0, nu * lat.laplacian_coefficient)],
              outputs=[acc], device=device)
    a = acc.numpy()[interior]
    np.testing.assert_allclose(a[:, 0], 2 * nu, rtol=2e-3)
    np.testing.assert_allclose(a[:, 1], 0.0, atol=2e-3 * 2 * nu)


@pytest.mark.parametrize("re_term", [2.1, 3.1])
def test_density_term_weight_is_n0_inside_and_leaves_n_as_it_was(device, re_term):
    """ppe.density_weight = "wendland": the same loop gives eq. (6)'s n bit for bit and the Wendland sum, which is
    the lattice's n0_density_term in the interior."""
    x, xa, lat, nl, kind, interior = setup(device)
    lat = LatticeConstants.compute(2, L0, 3.1 * L0, 4.0 * L0, 4.5 * L0, density_term_weight="wendland",
                                   re_density_term=re_term * L0)
    view, sup = nl.view(xa, kind), support(lat.re_density, 0)
    n, n_alone, term = (wp.zeros(len(x), dtype=float, device=device) for _ in range(3))
    wp.launch(nk.number_density_and_term, len(x), inputs=[view, sup, lat.re_density_term], outputs=[n, term],
              device=device)
    wp.launch(nk.number_density, len(x), inputs=[view, sup], outputs=[n_alone], device=device)
    np.testing.assert_array_equal(n.numpy(), n_alone.numpy())
    np.testing.assert_allclose(term.numpy()[interior], lat.n0_density_term, rtol=2e-6)


def test_density_term_weight_does_not_read_disorder_as_compression(device):
    """A measured arrangement: still water of the paper tank's former scheme (eq. (6)'s n in the density term) at
    l0 = 0.004 m after 1 s, 950 fluid particles from mid-depth, squeezed back by the column's fitted vertical strain
    (+0.434 %) to the lattice's particles per area (tests/data/still_water_arrangement.npz, positions in l0). Eq. (4)'s
    n at 3.1 l0 reads it 0.6 % denser than the lattice, which is why that term spread the water out; the Wendland
    sum at 2.1 l0 reads it within 0.1 % of n0. (Not any disorder: particles jiggled independently at random read
    denser in every kernel, the compact one most, by Jensen's inequality; still water's neighbours move together.)"""
    data = np.load(os.path.join(os.path.dirname(__file__), "data", "still_water_arrangement.npz"))
    x = np.zeros((len(data["x"]), 3))
    x[:, :2] = data["x"] * L0
    lo, hi = x.min(0), x.max(0)
    margin = 3.6 * L0
    interior = ((x[:, 0] > lo[0] + margin) & (x[:, 0] < hi[0] - margin) & (x[:, 1] > lo[1] + margin)
                & (x[:, 1] < hi[1] - margin))
    assert interior.sum() > 200
    kind = wp.zeros(len(x), dtype=wp.int32, device=device)
    nl = NeighbourList(len(x), 3.6 * L0, 120, lo - L0, hi + L0, device)
    xa = wp.array(x.astype(np.float32), dtype=wp.vec3, device=device)
    nl.build(xa)
    lat = LatticeConstants.compute(2, L0, 3.1 * L0, 3.1 * L0, 3.6 * L0, density_term_weight="wendland",
                                   re_density_term=2.1 * L0)
    n, term = (wp.zeros(len(x), dtype=float, device=device) for _ in range(2))
    wp.launch(nk.number_density_and_term, len(x), inputs=[nl.view(xa, kind), support(lat.re_density, 0),
                                                         lat.re_density_term], outputs=[n, term], device=device)
    mps = n.numpy()[interior].mean() / lat.n0
    smooth = term.numpy()[interior].mean() / lat.n0_density_term
    print(f"\nstill water's arrangement at the lattice's density: eq. (4) n / n0 {mps:.5f}, "
          f"Wendland 2.1 l0 {smooth:.5f}")
    assert mps > 1.004
    assert abs(smooth - 1.0) < 1e-3


def test_density_term_of_the_row_under_the_surface(device):
    """ppe.density_surface_row: under a flat lattice surface (the block's top row flagged), the row beneath reads
    the Wendland sum at 3.1 l0 3.1 % under n0 (its support lacks the row above the surface); the boost makes it n0,
    and the rows deeper, which have their whole support, are left as they are."""
    x, xa, lat, nl, kind, interior = setup(device)
    lat = LatticeConstants.compute(2, L0, 3.1 * L0, 4.0 * L0, 4.5 * L0, density_term_weight="wendland",
                                   re_density_term=3.1 * L0)
    row = np.rint(x[:, 1] / L0 - 0.5).astype(int)
    inner = (x[:, 0] > 4.5 * L0) & (x[:, 0] < NX * L0 - 4.5 * L0)
    surface = wp.array((row == NY - 1).astype(np.int32), dtype=wp.int32, device=device)
    view = nl.view(xa, kind)
    n, term = (wp.zeros(len(x), dtype=float, device=device) for _ in range(2))
    wp.launch(nk.number_density_and_term, len(x), inputs=[view, support(lat.re_density, 0), lat.re_density_term],
              outputs=[n, term], device=device)
    before = term.numpy() / lat.n0_density_term
    wp.launch(nk.density_term_under_surface, len(x), inputs=[view, surface, 1.5 * L0, lat.density_surface_boost],
              outputs=[term], device=device)
    after = term.numpy() / lat.n0_density_term
    under, deeper = inner & (row == NY - 2), inner & (row <= NY - 3) & (row >= 5)
    np.testing.assert_allclose(before[under], 1 / lat.density_surface_boost, rtol=1e-5)
    assert before[under].max() < 0.97
    np.testing.assert_allclose(after[under], 1.0, rtol=1e-5)
    np.testing.assert_array_equal(after[deeper], before[deeper])
    np.testing.assert_allclose(after[deeper], 1.0, rtol=1e-5)
