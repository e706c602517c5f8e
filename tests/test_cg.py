"""The conjugate-gradient solver against scipy on MPS-like SPD systems, with a true-residual stop."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import warp as wp

from mps_warp.physics.cg import ConjugateGradient
from mps_warp.kernels import pressure as pk
from support import inverse_diagonal as pk_jacobi


class CSROperator:
    """A scipy CSR matrix as the (row, coef, diag) arrays the PPE matvec kernel reads (the columns m-major, read
    flat: entry m of row i at m n + i)."""

    def __init__(self, A: sp.csr_matrix, device, dtype):
        n = A.shape[0]
        off = A - sp.diags(A.diagonal())
        off = off.tocsr()
        width = max(1, int(np.diff(off.indptr).max()))
        row = np.zeros((width, n), np.int32)
        coef = np.zeros((width, n))
        count = np.diff(off.indptr).astype(np.int32)
        for i in range(n):
            cols = off.indices[off.indptr[i]:off.indptr[i + 1]]
            vals = off.data[off.indptr[i]:off.indptr[i + 1]]
            row[: len(cols), i] = cols
            coef[: len(cols), i] = -vals  # matvec subtracts coef * x_j
        self.device = device
        self.n = n
        self.row = wp.array(row.ravel(), dtype=wp.int32, device=device)
        self.coef = wp.array(coef.ravel(), dtype=dtype, device=device)
        self.count = wp.array(count, dtype=wp.int32, device=device)
        self.diag = wp.array(A.diagonal(), dtype=dtype, device=device)

    def matvec(self, x, y, z, alpha, beta):
        wp.launch(pk.matvec, x.shape[0], inputs=[self.row, self.count, self.coef, self.n, self.diag, x, y, alpha, beta,
                                                 z], device=self.device)


def laplacian_2d(n, dirichlet_fraction=0.1, seed=0):
    """Graph Laplacian of a random-weighted 5-point grid, plus a diagonal for Dirichlet-like rows."""
    rng = np.random.default_rng(seed)
    N = n * n
    rows, cols, vals = [], [], []
    for i in range(n):
        for j in range(n):
            k = i * n + j
            for di, dj in ((1, 0), (0, 1)):
                if i + di < n and j + dj < n:
                    m = (i + di) * n + j + dj
                    w = rng.uniform(0.5, 1.5)
                    rows += [k, m]
                    cols += [m, k]
                    vals += [-w, -w]
    A = sp.coo_matrix((vals, (rows, cols)), shape=(N, N)).tocsr()
    d = -np.asarray(A.sum(axis=1)).ravel()
    d[rng.random(N) < dirichlet_fraction] += 1.0
    return (A + sp.diags(d)).tocsr()


@pytest.mark.parametrize("dtype,tol", [(wp.float64, 1e-10), (wp.float32, 1e-4)])
def test_cg_matches_scipy(device, dtype, tol):
    A = laplacian_2d(24)
    b = np.random.default_rng(1).normal(size=A.shape[0])
    op = CSROperator(A, device, dtype)
    cg = ConjugateGradient(A.shape[0], dtype, device, tol, 2000)
    x = wp.zeros(A.shape[0], dtype=dtype, device=device)
    cg.solve(op, wp.array(b, dtype=dtype, device=device), x)
    r = cg.result()
    exact = spla.spsolve(A.tocsc(), b)
    assert r.converged and r.iterations > 5
    true_res = np.linalg.norm(b - A @ x.numpy().astype(float)) / np.linalg.norm(b)
    assert true_res <= tol * 1.5  # the reported residual is the true one (computed in the solve's precision)
    assert r.residual == pytest.approx(true_res, rel=0.5, abs=tol * 0.1)
    np.testing.assert_allclose(x.numpy(), exact, rtol=0, atol=50 * tol * np.abs(exact).max())


def test_cg_warm_start_and_zero_rhs(device):
    A = laplacian_2d(16)
    b = np.random.default_rng(2).normal(size=A.shape[0])
    op = CSROperator(A, device, wp.float64)
    cg = ConjugateGradient(A.shape[0], wp.float64, device, 1e-8, 1000)
    exact = spla.spsolve(A.tocsc(), b)
    x = wp.array(exact, dtype=wp.float64, device=device)
    cg.solve(op, wp.array(b, dtype=wp.float64, device=device), x)
    assert cg.result().iterations == 0  # already converged: no iteration
    cg.solve(op, wp.zeros(A.shape[0], dtype=wp.float64, device=device), x)
    r = cg.result()
    assert r.converged and np.abs(x.numpy()).max() == 0.0


class CountingJacobi:
    """z = D^-1 r through the generic preconditioner path, counting its applications (the CPU runs the loops in
    Python, so the count is exact there; on CUDA the solve may be captured, so only the CPU counts)."""

    def __init__(self, diag):
        self.diag, self.applications = diag, 0

    def apply(self, r, z):
        self.applications += 1
        wp.launch(pk_jacobi, r.shape[0], inputs=[r, self.diag, z], device=r.device)


def test_preconditioner_applied_once_per_iteration_and_never_after_convergence():
    """One application per iteration plus one per restart that goes on iterating: none for the last check of the
    true residual (before 2026-12-16 that check came after an application it did not use), none at all for a
    warm start that has already converged."""
    A = laplacian_2d(16)
    b = np.random.default_rng(3).normal(size=A.shape[0])
    op = CSROperator(A, "cpu", wp.float64)
    cg = ConjugateGradient(A.shape[0], wp.float64, "cpu", 1e-8, 1000)
    x = wp.zeros(A.shape[0], dtype=wp.float64, device="cpu")
    m = CountingJacobi(op.diag)
    cg.solve(op, wp.array(b, dtype=wp.float64, device="cpu"), x, m)
    r = cg.result()
    assert r.converged and r.iterations > 5
    assert m.applications == r.iterations + 1, (m.applications, r.iterations)
    m.applications = 0
    cg.solve(op, wp.array(b, dtype=wp.float64, device="cpu"), x, m)  # from the converged solution
    assert cg.result().iterations == 0 and m.applications == 0


def test_cg_reports_non_convergence(device):
    A = laplacian_2d(24, dirichlet_fraction=0.01)
    b = np.ones(A.shape[0])
    cg = ConjugateGradient(A.shape[0], wp.float64, device, 1e-12, 5)
    x = wp.zeros(A.shape[0], dtype=wp.float64, device=device)
    cg.solve(CSROperator(A, device, wp.float64), wp.array(b, dtype=wp.float64, device=device), x)
    r = cg.result()
    assert not r.converged and r.iterations == 5 and r.residual > 1e-12


@pytest.mark.parametrize("count", [1, 7, 1000, 1024, 1025, 20001, 1024**2 + 5])
def test_dot_matches_numpy(device, count):
    """One tile, several (two passes), and over DOT_TILE^2 elements (three passes): a.b and a.c."""
    from mps_warp.physics.cg import Dot, pass_blocks

    rng = np.random.default_rng(count)
    a, b, c = (rng.normal(size=count) for _ in range(3))
    dot = Dot(count, wp.float64, device)
    assert len(pass_blocks(count)) == (1 if count <= 1024 else 2 if count <= 1024**2 else 3)
    out = wp.zeros(5, dtype=wp.float64, device=device)
    A, B, C = (wp.array(v, dtype=wp.float64, device=device) for v in (a, b, c))
    dot(A, B, out, 1)
    dot(A, B, out, 3, c=C)
    got = out.numpy()
    assert got[1] == pytest.approx(a @ b, rel=1e-12, abs=1e-12)
    assert got[3] == pytest.approx(a @ b, rel=1e-12, abs=1e-12)
    assert got[4] == pytest.approx(a @ c, rel=1e-12, abs=1e-12)
    assert got[0] == 0.0 and got[2] == 0.0  # nothing written outside the slots
    dot(A, B, out, 1)
    assert out.numpy()[1] == got[1]  # fixed summation order: bit for bit


def test_cg_captured_matches_direct(device):
    """On CUDA the whole solve (both loops) is captured in a graph; its answer is the direct solve's, bit for bit."""
    if not wp.get_device(device).is_cuda or not wp.is_conditional_graph_supported():
        pytest.skip("graph capture with conditional nodes needs CUDA")
    A = laplacian_2d(24)
    b = wp.array(np.random.default_rng(3).normal(size=A.shape[0]), dtype=wp.float64, device=device)
    op = CSROperator(A, device, wp.float64)
    cg = ConjugateGradient(A.shape[0], wp.float64, device, 1e-10, 2000)
    x_direct = wp.zeros(A.shape[0], dtype=wp.float64, device=device)
    cg.solve(op, b, x_direct)
    direct = cg.result()
    x = wp.zeros(A.shape[0], dtype=wp.float64, device=device)
    with wp.ScopedCapture(device=device) as capture:
        cg.solve(op, b, x)
    x.zero_()
    wp.capture_launch(capture.graph)
    captured = cg.result()
    assert captured.iterations == direct.iterations and captured.converged
    np.testing.assert_array_equal(x.numpy(), x_direct.numpy())
