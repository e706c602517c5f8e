"""Lattice constants n0, lambda and |F|0 against values computed by hand from the lattice sites."""

import math

import numpy as np
import pytest

from mps_warp.scene.lattice import LatticeConstants, lattice_offsets, weight


def test_weight_functions():
    re = 2.1
    # eq. (4): W(r) = re/(0.85 r + 0.15 re) - 1, finite at r = 0
    assert weight(np.array([0.0]), re)[0] == pytest.approx(1 / 0.15 - 1)
    assert weight(np.array([1.0]), re)[0] == pytest.approx(2.1 / (0.85 + 0.315) - 1)
    assert weight(np.array([re, 3.0]), re).tolist() == [0.0, 0.0]
    # eq. (3): re/r - 1
    assert weight(np.array([1.0]), re, "original")[0] == pytest.approx(1.1)


def test_n0_by_hand_at_2p1():
    # Within 2.1 l0 of a site: 4 at l0, 4 at sqrt(2) l0, 4 at 2 l0 (sqrt(5) = 2.24 is outside).
    l0, re = 0.01, 0.021
    expected = sum(4 * (re / (0.85 * r + 0.15 * re) - 1) for r in (l0, math.sqrt(2) * l0, 2 * l0))
    c = LatticeConstants.compute(2, l0, re, 0.04, 0.045)
    assert c.n0 == pytest.approx(expected, rel=1e-12)
    assert len(lattice_offsets(l0, re, 2)) == 12


def test_lambda_is_weighted_mean_square_distance():
    l0 = 1.0
    c = LatticeConstants.compute(2, l0, 2.1, 4.0, 4.5)
    off = lattice_offsets(l0, 4.0, 2)
    d = np.linalg.norm(off, axis=1)
    w = 4.0 / (0.85 * d + 0.6) - 1
    assert c.lam == pytest.approx((w * d**2).sum() / w.sum(), rel=1e-12)
    assert c.n0_laplacian == pytest.approx(w.sum(), rel=1e-12)
    # the Laplacian (7) of x^2 on the full lattice is exactly 2: 2D/(n0 lambda) * sum dx^2 W = 2
    assert c.laplacian_coefficient * (w * off[:, 0] ** 2).sum() == pytest.approx(2.0, rel=1e-12)


def test_gradient_radius_has_its_own_n0():
    one = LatticeConstants.compute(2, 1.0, 2.1, 4.0, 5.5)
    assert one.re_gradient == 2.1 and one.n0_gradient == one.n0  # by default the density's radius
    c = LatticeConstants.compute(2, 1.0, 2.1, 4.0, 5.5, re_gradient=5.0)
    assert c.n0 == one.n0 and c.n0_gradient == pytest.approx(LatticeConstants.compute(2, 1.0, 5.0, 4.0, 5.5).n0)
    assert c.pressure_gradient_coefficient == pytest.approx(2 / c.n0_gradient) and c.n0_gradient > 2 * c.n0


def test_f0_of_a_flat_surface():
    c = LatticeConstants.compute(2, 1.0, 2.1, 4.0, 4.5)
    # Half lattice below and beside the particle: F points up, |F| = D/n0 sum (-dy/r) W over dy < 0 sites.
    off = lattice_offsets(1.0, 2.1, 2)
    below = off[off[:, 1] < 0]
    d = np.linalg.norm(below, axis=1)
    f = 2 / c.n0 * ((-below[:, 1] / d) * (2.1 / (0.85 * d + 0.315) - 1)).sum()
    assert c.f0 == pytest.approx(f, rel=1e-12)
    assert 0.3 < c.f0 < 1.0


def test_three_dimensions_are_supported_by_the_formulas():
    c = LatticeConstants.compute(3, 1.0, 2.1, 4.0, 4.5)
    assert c.dimensions == 3 and c.n0 > LatticeConstants.compute(2, 1.0, 2.1, 4.0, 4.5).n0
