"""The matrix-free PPE operator equals the matrix of eq. (7) built independently, and is symmetric."""

import numpy as np
import pytest
import warp as wp

from support import SMALL
from mps_warp.case import parse_case
from mps_warp.scene.lattice import weight
from mps_warp.physics.solver import Solver



def test_operator_matches_independent_matrix(device):
    s = Solver(parse_case(SMALL), device)
    dt = s.partial_step("pressure_assembly")
    N = s.state.count
    x = s.state.x.numpy().astype(float)
    kind = s.particles.kind
    surface = s.state.surface.numpy()
    unknown = (kind != 2) & (surface == 0)
    assert 0 < surface[kind == 0].sum() < (kind == 0).sum()
    # independent: A_ii = sum over fluid/wall j of W(r_ij) + the air ghosts' weight n0 - sum over all j of W(r_ij),
    # A_ij = -W(r_ij) between unknowns; identity elsewhere
    d = np.linalg.norm(x[:, None, :2] - x[None, :, :2], axis=2)
    W = weight(d, s.lattice.re_laplacian)
    np.fill_diagonal(W, 0.0)
    air = np.maximum(s.lattice.n0_laplacian - W.sum(axis=1), 0.0)
    W[:, kind == 2] = 0.0
    A = np.where(unknown[:, None] & unknown[None, :], -W, 0.0)
    diag = np.where(unknown, W.sum(axis=1) + air, 1.0)
    deep = x[:, 1] < 0.2 - s.lattice.re_laplacian - s.case.spacing  # more than a support below the surface
    assert air[unknown & (kind == 1) & deep].max() < 1e-3 * s.lattice.n0_laplacian  # walls complete with dummies
    # near the free surface the unknowns miss part of their support: 0.09 n0 at most with one radius of 3.1 l0
    # (whose surface layer is thicker than 2.1 l0's), 0.1-0.2 n0 with the former 2.1 / 4.0 l0
    assert air[unknown & (kind == 0)].max() > 0.05 * s.lattice.n0_laplacian
    A[np.arange(N), np.arange(N)] = diag
    # matrix-free: apply to every unit vector
    P = s.pressure
    M = np.zeros((N, N))
    e = wp.zeros(N, dtype=wp.float64, device=device)
    z = wp.zeros(N, dtype=wp.float64, device=device)
    one, zero = wp.float64(1.0), wp.float64(0.0)
    for k in range(N):
        e.zero_()
        e[k : k + 1].fill_(1.0)
        P.matvec(e, z, z, alpha=one, beta=zero)
        M[:, k] = z.numpy()
    np.testing.assert_allclose(M, A, rtol=2e-5, atol=2e-5 * diag.max())
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-12 * diag.max())
    assert np.linalg.eigvalsh(M[np.ix_(unknown, unknown)]).min() > 0  # SPD on the unknowns


@pytest.mark.parametrize("term", ["signed", "compression"])
def test_source_term_is_eq_10(device, term):
    s = Solver(parse_case(SMALL + f"\n[ppe]\ngamma = 0.3\ndensity_term = '{term}'\n"), device)
    dt = s.partial_step("pressure_assembly")
    L = s.lattice
    n, div, b = s.state.n.numpy(), s.work.div.numpy(), s.pressure.b.numpy()
    unknown = (s.particles.kind != 2) & (s.state.surface.numpy() == 0)
    rho, gamma = 1000.0, 0.3
    compression = (n - L.n0) / L.n0
    if term == "compression":
        # the unknowns under the free surface whose support it cuts read n < n0: the term must drop there
        assert (compression[unknown] < -1e-3).any()
        compression = np.maximum(compression, 0.0)
    S = (1 - gamma) * rho / dt * div - gamma * rho / dt**2 * compression
    np.testing.assert_allclose(b[unknown], (-S / L.laplacian_coefficient)[unknown], rtol=1e-5,
                               atol=1e-6 * np.abs(b).max())
    assert np.all(b[~unknown] == 0)


def test_dummy_pressure_wall_and_hydrostatic(device):
    """walls.dummy_pressure: 'wall' copies the parent wall particle's pressure into each dummy; 'hydrostatic' adds
    rho g . (x_dummy - x_wall), i.e. rho |g| times the depth of the dummy under its wall particle."""
    from mps_warp.scene.particles import DUMMY

    for mode in ("wall", "hydrostatic"):
        s = Solver(parse_case(SMALL + f"[walls]\ndummy_pressure = '{mode}'\n"), device)
        s.step()
        kind, parent = s.particles.kind, s.state.parent.numpy()
        x, p = s.state.x.numpy(), s.state.p.numpy().astype(float)
        dummy = np.flatnonzero(kind == DUMMY)
        extra = p[dummy] - p[parent[dummy]]
        expected = 0.0 if mode == "wall" else 1000.0 * 9.81 * (x[parent[dummy], 1] - x[dummy, 1])
        np.testing.assert_allclose(extra, expected, atol=1e-6 * max(1.0, p.max()))
        if mode == "hydrostatic":  # the dummies under the bottom wall carry up to rho g (layers l0) more
            assert expected.max() > 0.9 * 1000.0 * 9.81 * s.case.spacing
