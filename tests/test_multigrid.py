"""The multigrid preconditioner (mps_warp/multigrid.py): a fixed SPD operator, Galerkin coarse operators,
PCG to the Jacobi answer in far fewer iterations, bit-identical repeats."""

import numpy as np
import pytest
import scipy.sparse as sp
import warp as wp

from mps_warp.case import parse_case
from mps_warp.physics.cg import ConjugateGradient
from mps_warp.kernels import multigrid as mk
from mps_warp.kernels import pressure as pk
from mps_warp.physics.multigrid import Multigrid
from mps_warp.physics.solver import Solver

from support import SMALL, Jacobi


def water_in_tank(width: float, height: float, water_x: float, water_y: float) -> str:
    """A case: water [0, water_x] x [0, water_y] in a tank width x height, l0 = 0.01 m."""
    return f"""
[particles]
spacing = 0.01
[time]
end = 0.01
dt = 0.001
velocity_scale = 1.0
[tank]
width = {width}
height = {height}
[[fluid]]
x = [0.0, {water_x}]
y = [0.0, {water_y}]
"""


DEEP = water_in_tank(0.12, 0.9, 0.12, 0.8)


def assembled(text, device):
    """A Solver with its PPE assembled at the first step's predicted positions."""
    s = Solver(parse_case(text), device)
    s.partial_step("pressure_assembly")
    return s


def ppe_matrix(P) -> sp.csr_matrix:
    """The PPE operator as a scipy matrix, from its assembled arrays."""
    row, coef, count, diag = P.row.numpy(), P.coef.numpy().astype(float), P.row_count.numpy(), P.diag.numpy()
    n = len(diag)
    i = np.concatenate([np.full(c, k) for k, c in enumerate(count)] + [np.zeros(0, int)])
    j = np.concatenate([row[:c, k] for k, c in enumerate(count)] + [np.zeros(0, int)])
    v = -np.concatenate([coef[:c, k] for k, c in enumerate(count)] + [np.zeros(0)])
    return (sp.coo_matrix((v, (i, j)), shape=(n, n)) + sp.diags(diag.astype(float))).tocsr()


def multigrid_for(s, **options):
    P = s.pressure
    mg = Multigrid(s.state.count, P.dtype, s.device, s.particles.lower, s.particles.upper, s.case.spacing,
                   s.lattice.re_laplacian, **options)
    mg.setup(P, s.state.x, s.state.kind, s.state.surface)
    return mg


def apply(mg, v, device):
    r = wp.array(v, dtype=wp.float64, device=device)
    z = wp.zeros_like(r)
    mg.apply(r, z)
    return z.numpy()


def stencil_matrix(level) -> np.ndarray:
    """A level's stencil array as a dense (cells, cells) matrix."""
    st, s, ny = level.stencil.numpy(), level.s, level.ny
    n = level.cells
    M = np.zeros((n, n))
    for c in range(n):
        ci, cj = divmod(c, ny)
        for dx in range(-s, s + 1):
            for dy in range(-s, s + 1):
                a = st[c, (dx + s) * (2 * s + 1) + dy + s]
                if a != 0.0:
                    M[c, (ci + dx) * ny + cj + dy] += a
    return M


def test_vcycle_is_symmetric_positive_definite(device):
    s = assembled(SMALL, device)
    mg = multigrid_for(s)
    assert len(mg.levels) >= 3
    n = s.state.count
    M = np.stack([apply(mg, e, device) for e in np.eye(n)], axis=1)  # column k = M e_k
    scale = np.abs(M).max()
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-13 * scale)
    rng = np.random.default_rng(0)
    x, y = rng.normal(size=n), rng.normal(size=n)
    assert x @ apply(mg, y, device) == pytest.approx(y @ apply(mg, x, device), rel=1e-12)
    assert np.linalg.eigvalsh(0.5 * (M + M.T)).min() > 1e-6 * scale


def test_coarse_operators_are_galerkin_products(device):
    s = assembled(SMALL, device)
    mg = multigrid_for(s)
    A = ppe_matrix(s.pressure)
    cell = mg.cell_of.numpy()
    unknown = cell >= 0
    assert unknown.sum() == ((s.particles.kind != 2) & (s.state.surface.numpy() == 0)).sum()
    L1 = mg.levels[0]
    idx = np.flatnonzero(unknown)
    R = sp.csr_matrix((np.ones(len(idx)), (cell[idx], idx)), shape=(L1.cells, len(cell)))
    expected = (R @ A @ R.T).toarray()
    empty = np.asarray(R.sum(axis=1)).ravel() == 0
    expected[empty, empty] = 1.0  # empty cells are identity rows
    got = stencil_matrix(L1)
    # stored in float32 (mps_warp/multigrid.py STENCIL_DTYPE): the float64 sums of float32 weights are exact, so the
    # stencil is the exact product rounded once
    np.testing.assert_array_equal(got, expected.astype(np.float32))
    assert (L1.active.numpy() == ~empty).all()
    for fine, coarse in zip(mg.levels, mg.levels[1:]):
        f = np.arange(fine.cells)
        fi, fj = np.divmod(f, fine.ny)
        live = fine.active.numpy() == 1
        R2 = sp.csr_matrix((np.ones(live.sum()), ((fi // 2 * coarse.ny + fj // 2)[live], f[live])),
                           shape=(coarse.cells, fine.cells))
        expected = (R2 @ sp.csr_matrix(stencil_matrix(fine)) @ R2.T).toarray()
        empty = np.asarray(R2.sum(axis=1)).ravel() == 0
        expected[empty, empty] = 1.0
        np.testing.assert_array_equal(stencil_matrix(coarse), expected.astype(np.float32))


def test_coarsest_grid_is_solved_exactly(device):
    """The coarsest level's dense inverse (Cholesky at setup) inverts its Galerkin operator, and applying it to a
    residual gives the exact solve."""
    s = assembled(DEEP, device)
    mg = multigrid_for(s)
    C = mg.levels[-1]
    A = stencil_matrix(C)
    empty = C.active.numpy() == 0
    A[empty, empty] = 1.0  # identity rows, as in the V-cycle
    inverse = mg.inverse.numpy()
    assert C.cells > 1 and (~empty).sum() > 1
    np.testing.assert_allclose(inverse @ A, np.eye(C.cells), atol=1e-9)
    r = np.random.default_rng(1).normal(size=C.cells)
    C.r.assign(wp.array(r, dtype=wp.float64, device=device))
    wp.launch(mk.coarsest_apply, dim=C.cells, device=device, inputs=[mg.inverse, C.r, C.z])
    np.testing.assert_allclose(A @ C.z.numpy(), r, atol=1e-9 * np.abs(r).max())


def vcycle_reference(mg, A, r: np.ndarray) -> np.ndarray:
    """z = M r written out in numpy from the setup's arrays (mps_warp/multigrid.py's docstring): a damped-Jacobi
    sweep from zero, the residual restricted to the cells (active children only on the cell levels), the coarse
    cycle scaled by `correction` and prolonged (not onto empty cells), a second sweep; the coarsest grid solved
    with its active couplings, identity rows on empty cells."""
    c, levels = float(mg.correction), mg.levels

    def prolongation(fine, coarse):
        fi, fj = np.divmod(np.arange(fine.cells), fine.ny)
        return sp.csr_matrix((np.ones(fine.cells), (np.arange(fine.cells), fi // 2 * coarse.ny + fj // 2)),
                             shape=(fine.cells, coarse.cells))

    def cycle(k, rk):
        L = levels[k]
        live = L.active.numpy() == 1
        M = stencil_matrix(L)
        if k == len(levels) - 1:
            M[:, ~live] = 0.0
            M[~live, ~live] = 1.0
            return np.linalg.solve(M, rk)
        wd = L.wd.numpy()
        P = prolongation(L, levels[k + 1])
        y = wd * rk
        e = cycle(k + 1, P.T @ ((rk - M @ y) * live))
        y = y + c * live * (P @ e)
        return y + wd * (rk - M @ y)

    wd, cell = mg.wd.numpy(), mg.cell_of.numpy()
    idx = np.flatnonzero(cell >= 0)
    P1 = sp.csr_matrix((np.ones(len(idx)), (idx, cell[idx])), shape=(len(cell), levels[0].cells))
    z = wd * r
    z = z + c * (P1 @ cycle(0, P1.T @ (r - A @ z)))
    return z + wd * (r - A @ z)


@pytest.mark.parametrize("text", [SMALL, DEEP], ids=["small", "deep"])
def test_vcycle_matches_its_formula(device, text):
    """The V-cycle's kernels (cell levels with clamped, unconditional loads) against the cycle written in numpy."""
    s = assembled(text, device)
    mg = multigrid_for(s)
    A = ppe_matrix(s.pressure)
    r = np.random.default_rng(2).normal(size=s.state.count)
    expected = vcycle_reference(mg, A, r)
    got = apply(mg, r, device)
    error = np.abs(got - expected).max() / np.abs(expected).max()
    assert error < 1e-11, error


COLUMN = water_in_tank(0.4, 0.3, 0.1, 0.2)  # a water column in a tank mostly empty


@pytest.mark.parametrize("tail_cells", [0, 1024], ids=["level_by_level", "tail"])
def test_vcycle_that_skips_zeros_gives_the_same_values(device, tail_cells):
    """The CPU's V-cycle variant (kernels/multigrid.py level_kernels, skip_zeros: zero stencil terms and empty
    children left out) against the plain one on the same device, on a water column in a tank mostly empty (most
    cells empty, their rows one term): bit for bit (only exact zeros are skipped)."""
    s = assembled(COLUMN, device)
    plain, skipping = multigrid_for(s, tail_cells=tail_cells), multigrid_for(s, tail_cells=tail_cells)
    plain.skip_zeros, skipping.skip_zeros = False, True
    active = plain.levels[0].active.numpy()
    assert active.mean() < 0.5  # most of level 1 is empty
    r = np.random.default_rng(5).normal(size=s.state.count)
    a, b = apply(plain, r, device), apply(skipping, r, device)
    assert np.abs(a).max() > 0
    np.testing.assert_array_equal(a, b)


def test_small_levels_in_one_launch_match_one_launch_per_level(device, monkeypatch):
    """The V-cycle's tail (the levels of at most TAIL_CELLS cells in one block, kernels/multigrid.py `tail_cycle`)
    against the same cycle launched level by level: the same functions in the same order, so bit for bit on the
    CPU; a missing barrier between levels would read half-updated levels (the DEEP tail's first level, 558 cells,
    takes the block's 256 threads three rounds). On the CPU a block has one thread unless Warp's cooperative CPU
    blocks are on, so they are turned on here (without the first barrier this test then fails on the CPU too)."""
    if hasattr(wp.config, "enable_cpu_blocks"):
        monkeypatch.setattr(wp.config, "enable_cpu_blocks", True)
    s = assembled(DEEP, device)
    fused, split = multigrid_for(s), multigrid_for(s, tail_cells=0)
    assert fused.tail == 1 and split.tail is None and fused.levels[1].cells > 256
    r = np.random.default_rng(4).normal(size=s.state.count)
    a, b = apply(fused, r, device), apply(split, r, device)
    if wp.get_device(device).is_cpu:
        np.testing.assert_array_equal(a, b)
    else:
        assert np.abs(a - b).max() <= 1e-13 * np.abs(b).max()
    for _ in range(3):  # and repeats give the same again
        np.testing.assert_array_equal(apply(fused, r, device), a)


def solve(s, preconditioner, tolerance=1e-8):
    P = s.pressure
    cg = ConjugateGradient(s.state.count, P.dtype, s.device, tolerance, 5000)
    x = wp.zeros(s.state.count, dtype=P.dtype, device=s.device)
    cg.solve(P, P.b, x, preconditioner)
    return x.numpy(), cg.result()


def test_multigrid_pcg_matches_jacobi_in_far_fewer_iterations(device):
    s = assembled(DEEP, device)  # 80 rows deep
    x_jacobi, jacobi = solve(s, None)
    x_mg, mg = solve(s, multigrid_for(s))
    assert jacobi.converged and mg.converged
    assert mg.iterations * 5 <= jacobi.iterations, (mg.iterations, jacobi.iterations)
    np.testing.assert_allclose(x_mg, x_jacobi, rtol=0, atol=1e-6 * np.abs(x_jacobi).max())
    # the Jacobi object through the generic path is the fused Jacobi, bit for bit
    x_object, obj = solve(s, Jacobi(s.pressure.diag))
    assert obj.iterations == jacobi.iterations
    np.testing.assert_array_equal(x_object, x_jacobi)


def test_multigrid_solve_is_deterministic(device):
    s = assembled(DEEP, device)
    first = solve(s, multigrid_for(s))
    again = solve(s, multigrid_for(s))  # setup (sort, coarse operators) and solve both repeated
    assert first[1].iterations == again[1].iterations
    np.testing.assert_array_equal(first[0], again[0])


def test_solver_with_multigrid_case_key(device):
    """ppe.preconditioner = "multigrid" through the Solver: same pressure as Jacobi after a few steps."""
    text = DEEP.replace("end = 0.01", "end = 0.005") + "\n[output]\nvtk = false\n"
    runs = {}
    for name in ("jacobi", "multigrid"):
        s = Solver(parse_case(text + f'\n[ppe]\npreconditioner = "{name}"\ntolerance = 1e-9\n'), device)
        iterations = [s.step().cg_iterations for _ in range(3)]
        runs[name] = (s.state.p.numpy(), iterations)
    (p_j, it_j), (p_m, it_m) = runs["jacobi"], runs["multigrid"]
    np.testing.assert_allclose(p_m, p_j, rtol=0, atol=1e-4 * np.abs(p_j).max())
    assert sum(it_m) * 4 <= sum(it_j), (it_m, it_j)


def test_grid_that_misses_particles_still_preconditions(device):
    """Particles above the grid (spray over an open tank: the Solver's grid stops at the tank's top) are clamped
    into its top cells: the V-cycle stays symmetric and PCG reaches the Jacobi answer. With 5 of 80 rows above
    the grid it needs about as few iterations as a full grid; with 50 of 80 above (far beyond any spray) it is
    slower but still converges, in fewer iterations than Jacobi (measured on the CPU: 39 against 68; full grid 10)."""
    s = assembled(DEEP, device)  # 80 rows deep
    P = s.pressure
    x_jacobi, jacobi = solve(s, None)
    x_full, full = solve(s, multigrid_for(s))
    rng = np.random.default_rng(1)
    u, w = rng.normal(size=s.state.count), rng.normal(size=s.state.count)
    for top, most in ((0.75, 1.5 * full.iterations), (0.3, jacobi.iterations)):
        upper = s.particles.upper.copy()
        upper[1] = top
        cut = Multigrid(s.state.count, P.dtype, s.device, s.particles.lower, upper, s.case.spacing,
                        s.lattice.re_laplacian)
        cut.setup(P, s.state.x, s.state.kind, s.state.surface)
        assert u @ apply(cut, w, device) == pytest.approx(w @ apply(cut, u, device), rel=1e-12)
        x_cut, result = solve(s, cut)
        assert result.converged
        np.testing.assert_allclose(x_cut, x_jacobi, rtol=0, atol=1e-6 * np.abs(x_jacobi).max())
        assert result.iterations <= most, (top, result.iterations, full.iterations, jacobi.iterations)


def test_kept_coarse_operators_are_rebuilt_on_schedule_and_keep_the_cycle_spd(device):
    """ppe.multigrid_every = 4: the coarse operators are built at steps 1, 5, 9 and after an invalidation, and kept
    bit for bit in between; with kept ones (from an older operator) the V-cycle is still symmetric positive
    definite, and CG needs at most 10 % more iterations over 40 dam-break steps than with a build at every step
    (measured +5.1 % at multigrid_every = 10 over 400 steps, +4.1 % over 200: mps_warp/multigrid.py)."""
    import os

    from mps_warp.case import load_case

    path = os.path.join(os.path.dirname(__file__), "..", "cases", "dam_break.toml")
    s = Solver(load_case(path, ["ppe.multigrid_every=4"]), device)
    mg = s.pressure.multigrid
    builds, stencils = [], []
    for _ in range(10):
        s.step()
        builds.append(int(mg.coarse_builds.numpy()[0]))
        stencils.append(mg.cell_stencil.numpy().copy())
    assert builds == [1, 1, 1, 1, 2, 2, 2, 2, 3, 3]
    for k in range(1, 10):
        same = np.array_equal(stencils[k], stencils[k - 1])
        assert same == (builds[k] == builds[k - 1]), f"step {k + 1}"
    mg.invalidate()
    s.step()
    assert int(mg.coarse_builds.numpy()[0]) == 4
    s.step()  # the cycle of this step: the particle level's current operator, coarse operators a step older
    n = s.state.count
    M = np.stack([apply(mg, e, device) for e in np.eye(n)], axis=1)
    scale = np.abs(M).max()
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-13 * scale)
    assert np.linalg.eigvalsh(0.5 * (M + M.T)).min() > 1e-6 * scale
    iterations = {}
    for every in (1, 10):
        run = Solver(load_case(path, [f"ppe.multigrid_every={every}"]), device)
        iterations[every] = np.mean([run.step().cg_iterations for _ in range(40)])
    assert iterations[10] <= 1.10 * iterations[1], iterations


class WholeCycle:
    """The multigrid through the generic preconditioner path: every sweep of the cycle in its own launch."""

    def __init__(self, mg):
        self.mg = mg

    def apply(self, r, z):
        self.mg.apply(r, z)


def test_cycle_ends_fused_into_cg_give_the_same_solve(device):
    """CG fuses the V-cycle's first sweep (z = wd r) into its update and the last (z += wd t) into the r.z / r.r
    pass (mps_warp/cg.py, `split_ends`): the same iterations and the same solution bit for bit as the cycle run
    whole (a size over one dot tile, so the fused pass's tile edges and the later passes are exercised)."""
    s = assembled(DEEP, device)
    assert s.state.count > 1024
    mg = multigrid_for(s)
    assert mg.split_ends
    x_fused, fused = solve(s, mg)
    x_whole, whole = solve(s, WholeCycle(mg))
    assert fused.converged and fused.iterations == whole.iterations > 3
    np.testing.assert_array_equal(x_fused, x_whole)
