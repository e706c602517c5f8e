"""Aggregation multigrid for the PPE (mps_warp/multigrid.py): setup and V-cycle kernels.

Level 0 is the particles (the matrix-free PPE operator of kernels/pressure.py); level 1 is a Cartesian grid
of square cells over the domain, each unknown particle aggregated into the cell holding it; level k + 1
aggregates 2 x 2 cells of level k. Prolongation is piecewise constant, restriction its transpose, and the
coarse operators are Galerkin products R A P stored as dense stencils: `stencil[c, (dx + s) (2 s + 1) + dy + s]`
couples cell c = i ny + j to cell (i + dx, j + dy). Every sum is a gather in a fixed order (particles of a cell
in sorted order, children of a cell in a fixed order), so the result does not depend on thread scheduling.
"""

from typing import Any, NamedTuple

import warp as wp

from .options import MODULE_OPTIONS
from .pressure import is_unknown

wp.set_module_options(MODULE_OPTIONS)


@wp.func
def stencil_index(dx: int, dy: int, s: int) -> int:
    return (dx + s) * (2 * s + 1) + dy + s


@wp.func
def coarsest_row(inverse: wp.array2d(dtype=Any), r: wp.array(dtype=Any), o: int, i: int):
    """(A^-1 r)_i on the coarsest grid (its cells from r[o]), a fixed-order sum."""
    acc = r.dtype(0.0)
    for j in range(inverse.shape[0]):
        acc += inverse[i, j] * r[o + j]
    return acc


# -- setup ---------------------------------------------------------------------------------------------
@wp.kernel
def assign_cells(
    x: wp.array(dtype=wp.vec3),
    kind: wp.array(dtype=wp.int32),
    surface: wp.array(dtype=wp.int32),
    lower: wp.vec3,
    inv_h: float,
    nx: int,
    ny: int,
    cell_of: wp.array(dtype=wp.int32),
    keys: wp.array(dtype=wp.int32),
    order: wp.array(dtype=wp.int32),
):
    """cell_of[i]: the level-1 cell holding unknown i (positions clamped into the grid), -1 off the unknowns.
    keys/order: the sort input (cell, or nx ny to sort last; particle index)."""
    i = wp.tid()
    c = int(-1)
    if is_unknown(kind[i], surface[i]):
        ci = wp.clamp(int(wp.floor((x[i][0] - lower[0]) * inv_h)), 0, nx - 1)
        cj = wp.clamp(int(wp.floor((x[i][1] - lower[1]) * inv_h)), 0, ny - 1)
        c = ci * ny + cj
    cell_of[i] = c
    if c >= 0:
        keys[i] = c
    else:
        keys[i] = nx * ny
    order[i] = i


@wp.kernel
def weighted_inverse(diag: wp.array(dtype=Any), omega: Any, wd: wp.array(dtype=Any)):
    """wd = omega / diag (the damped-Jacobi smoother)."""
    i = wp.tid()
    wd[i] = omega / diag[i]


@wp.kernel
def coarse_due(since: wp.array(dtype=wp.int32), every: int, due: wp.array(dtype=wp.int32)):
    """due = 1 (and the count restarts) once the coarse operators are `every` steps old or were invalidated
    (since >= every); else due = 0 and they grow a step older."""
    if since[0] >= every:
        due[0] = 1
        since[0] = 1
    else:
        due[0] = 0
        since[0] = since[0] + 1


@wp.kernel
def count_build(builds: wp.array(dtype=wp.int32)):
    builds[0] = builds[0] + 1


@wp.kernel
def cell_ranges(keys: wp.array(dtype=wp.int32), n: int, cells: int, start: wp.array(dtype=wp.int32),
                end: wp.array(dtype=wp.int32)):
    """From the sorted keys: the particles of cell c are order[start[c] : end[c]] (start = end = 0 if none)."""
    k = wp.tid()
    c = keys[k]
    if c < cells:
        if k == 0 or keys[k - 1] != c:
            start[c] = k
        if k == n - 1 or keys[k + 1] != c:
            end[c] = k + 1


# -- V-cycle -------------------------------------------------------------------------------------------
# Down: one damped-Jacobi sweep from zero (z = omega D^-1 r), its residual t = r - A z, restricted. Up:
# z += c P e (the coarse correction e, scaled by c), its residual t = r - A z, and z += omega D^-1 t.
# On the particles these are separate passes around the PPE matvec (kernels/pressure.py: fusing them, which
# gathers three arrays per neighbour instead of one, was slower on the CPU: 0.29 + 0.42 ms against
# 0.24 + 0.26 ms per cycle at 2,192 particles). On the cell levels each direction is one fused pass that
# recomputes the pre-smoothed z where it is needed.
@wp.kernel
def scale_by(wd: wp.array(dtype=Any), r: wp.array(dtype=Any), z: wp.array(dtype=Any)):
    """z = wd r (one damped-Jacobi sweep from zero, wd = omega / diag)."""
    i = wp.tid()
    z[i] = wd[i] * r[i]


@wp.kernel
def add_scaled(wd: wp.array(dtype=Any), t: wp.array(dtype=Any), z: wp.array(dtype=Any)):
    """z += wd t (a damped-Jacobi sweep, t the residual of z)."""
    i = wp.tid()
    z[i] = z[i] + wd[i] * t[i]


@wp.kernel
def restrict_particles(order: wp.array(dtype=wp.int32), start: wp.array(dtype=wp.int32),
                       end: wp.array(dtype=wp.int32), t: wp.array(dtype=Any), rc: wp.array(dtype=Any)):
    """rc = R t: each cell sums its particles, in sorted order."""
    c = wp.tid()
    acc = rc.dtype(0.0)
    for k in range(start[c], end[c]):
        acc += t[order[k]]
    rc[c] = acc


@wp.kernel
def prolong_particles(cell_of: wp.array(dtype=wp.int32), e: wp.array(dtype=Any), scale: Any,
                      z: wp.array(dtype=Any)):
    """z += scale P e: each unknown takes its cell's correction."""
    i = wp.tid()
    c = cell_of[i]
    if c >= 0:
        z[i] = z[i] + scale * e[c]


def _named(func, name: str):
    func.__name__ = func.__qualname__ = name
    return func


class LevelKernels(NamedTuple):
    down_cells: wp.Kernel
    up_cells: wp.Kernel
    tail_cycle: wp.Kernel
    galerkin_particles: wp.Kernel
    galerkin_cells: wp.Kernel


def level_kernels(S: int, skip_zeros: bool = False, setup: "LevelKernels | None" = None) -> LevelKernels:
    """The V-cycle and setup kernels of cell levels of stencil half-width S (a compile-time constant).

    The stencil loops unroll and every load is unconditional: neighbour indices are clamped into the grid, where
    the Galerkin stencil's coefficients toward cells off the grid are zero, so those terms add exact zeros; an
    empty cell's row is the identity (centre 1, omega / diag = omega), so the sums need no branch on it either.
    A thread's loads can then all be in flight at once (loops to a run-time half-width that skip zero coefficients
    were latency-bound by one load round trip per stencil entry: bench/NOTES.md). Only exact zeros are added.

    skip_zeros (the CPU's variant: one thread runs every cell in turn, so work not done is time saved): the V-cycle
    skips the terms of zero stencil coefficients and the residuals of empty children, which add exact zeros, so
    both variants give the same values (up to the sign of a zero). An empty cell's row is then one term, not
    (2 S + 1)^2. setup: the variant's setup kernels (galerkin_*) are the plain variant's, given here.
    """

    W = (2 * S + 1) ** 2
    tag = "_skip" if skip_zeros else ""

    # The cell functions address a level inside flat buffers: its stencil rows from `so` (W entries a row), its
    # cells' other arrays from `o` (mps_warp/multigrid.py keeps every cell level in one set of buffers, so that
    # one launch can run the small levels: `tail_cycle`).
    def residual_of_jacobi(stencil: wp.array(dtype=Any), so: int, wd: wp.array(dtype=Any), r: wp.array(dtype=Any),
                           o: int, nx: int, ny: int, f: int, omega: Any):
        """(r - A z)_f with z = omega D^-1 r on a cell level."""
        fi = f / ny
        fj = f - fi * ny
        acc = r[o + f]
        for dx in range(wp.static(-S), wp.static(S + 1)):
            base = o + wp.clamp(fi + dx, 0, nx - 1) * ny
            for dy in range(wp.static(-S), wp.static(S + 1)):
                g = base + wp.clamp(fj + dy, 0, ny - 1)
                a = r.dtype(stencil[so + f * W + stencil_index(dx, dy, S)])
                if wp.static(skip_zeros):
                    if a != r.dtype(0.0):
                        acc -= a * wd[g] * r[g]
                else:
                    acc -= a * wd[g] * r[g]
        return acc

    residual_of_jacobi = wp.func(_named(residual_of_jacobi, f"residual_of_jacobi_s{S}{tag}"))

    def down_cell(c: int, stencil: wp.array(dtype=Any), so: int, active: wp.array(dtype=wp.int32),
                  wd: wp.array(dtype=Any), r: wp.array(dtype=Any), o: int, nxf: int, nyf: int, omega: Any, ny: int):
        """(R (r - A z))_c, z = omega D^-1 r: coarse cell c sums the residuals of its active children."""
        ci = c / ny
        cj = c - ci * ny
        acc = r.dtype(0.0)
        for u in range(2):
            for v in range(2):
                fi = 2 * ci + u
                fj = 2 * cj + v
                f = wp.min(fi, nxf - 1) * nyf + wp.min(fj, nyf - 1)
                keep = int(fi < nxf) * int(fj < nyf) * active[o + f]
                if wp.static(skip_zeros):
                    if keep == 1:
                        acc += residual_of_jacobi(stencil, so, wd, r, o, nxf, nyf, f, omega)
                else:
                    residual = residual_of_jacobi(stencil, so, wd, r, o, nxf, nyf, f, omega)
                    acc += wp.where(keep == 1, residual, r.dtype(0.0))
        return acc

    down_cell = wp.func(_named(down_cell, f"down_cell_s{S}{tag}"))

    def smoothed_cell(g: int, active: wp.array(dtype=wp.int32), r: wp.array(dtype=Any), wd: wp.array(dtype=Any),
                      o: int, nyf: int, e: wp.array(dtype=Any), oe: int, ny: int, scale: Any):
        """omega r_g / diag_g + scale e[parent of g] (no correction on empty cells)."""
        gi = g / nyf
        zg = wd[o + g] * r[o + g]
        zg += wp.where(active[o + g] == 1, scale, r.dtype(0.0)) * e[oe + (gi / 2) * ny + (g - gi * nyf) / 2]
        return zg

    smoothed_cell = wp.func(_named(smoothed_cell, f"smoothed_cell_s{S}{tag}"))

    def up_cell(f: int, stencil: wp.array(dtype=Any), so: int, active: wp.array(dtype=wp.int32),
                wd: wp.array(dtype=Any), r: wp.array(dtype=Any), o: int, nxf: int, nyf: int, e: wp.array(dtype=Any),
                oe: int, ny: int, scale: Any):
        """z_f = y + omega D^-1 (r - A y), y = omega D^-1 r + scale P e (wd = omega / diag), on a cell level."""
        fi = f / nyf
        fj = f - fi * nyf
        acc = r[o + f]
        if wp.static(skip_zeros):
            if active[o + f] == 0:  # an identity row (the galerkin kernels' invariant): its one term, the centre's
                y = smoothed_cell(f, active, r, wd, o, nyf, e, oe, ny, scale)
                return y + wd[o + f] * (acc - y)
        for dx in range(wp.static(-S), wp.static(S + 1)):
            base = wp.clamp(fi + dx, 0, nxf - 1) * nyf
            for dy in range(wp.static(-S), wp.static(S + 1)):
                g = base + wp.clamp(fj + dy, 0, nyf - 1)
                a = r.dtype(stencil[so + f * W + stencil_index(dx, dy, S)])
                if wp.static(skip_zeros):
                    if a != r.dtype(0.0):
                        acc -= a * smoothed_cell(g, active, r, wd, o, nyf, e, oe, ny, scale)
                else:
                    acc -= a * smoothed_cell(g, active, r, wd, o, nyf, e, oe, ny, scale)
        return smoothed_cell(f, active, r, wd, o, nyf, e, oe, ny, scale) + wd[o + f] * acc

    up_cell = wp.func(_named(up_cell, f"up_cell_s{S}{tag}"))

    def down_cells(stencil: wp.array(dtype=Any), active: wp.array(dtype=wp.int32), wd: wp.array(dtype=Any), nxf: int,
                   nyf: int, omega: Any, r: wp.array(dtype=Any), ny: int, rc: wp.array(dtype=Any)):
        """rc = R (r - A z), z = omega D^-1 r, one coarse cell per thread (stencil: the fine level's, flat)."""
        c = wp.tid()
        rc[c] = down_cell(c, stencil, 0, active, wd, r, 0, nxf, nyf, omega, ny)

    def up_cells(stencil: wp.array(dtype=Any), active: wp.array(dtype=wp.int32), wd: wp.array(dtype=Any), nxf: int,
                 nyf: int, e: wp.array(dtype=Any), ny: int, scale: Any, r: wp.array(dtype=Any),
                 z: wp.array(dtype=Any)):
        """z = y + omega D^-1 (r - A y), y = omega D^-1 r + scale P e, one cell per thread."""
        f = wp.tid()
        z[f] = up_cell(f, stencil, 0, active, wd, r, 0, nxf, nyf, e, 0, ny, scale)

    def tail_cycle(stencil: wp.array(dtype=Any), active: wp.array(dtype=wp.int32), wd: wp.array(dtype=Any),
                   r: wp.array(dtype=Any), z: wp.array(dtype=Any), meta: wp.array2d(dtype=wp.int32), first: int,
                   last: int, inverse: wp.array2d(dtype=Any), omega: Any, scale: Any):
        """One block: the V-cycle from cell level `first` (its r restricted already) down to the coarsest
        (`last`, solved through its dense inverse) and back up to z of level `first`, every level of half-width S.
        meta[k] = (nx, ny, cell offset, stencil offset) of level k in the flat buffers. The block's threads share
        each level's cells; a block-wide reduction (wp.tile_sum, which synchronises the block) separates the levels.
        The same functions as down_cells / up_cells / coarsest_apply, in the same order: the same values."""
        _block, lane = wp.tid()
        threads = wp.block_dim()
        for k in range(first, last):
            nxd = meta[k, 0]
            nyd = meta[k, 1]
            nyc = meta[k + 1, 1]
            offset = meta[k + 1, 2]
            for c in range(lane, meta[k + 1, 0] * nyc, threads):
                r[offset + c] = down_cell(c, stencil, meta[k, 3], active, wd, r, meta[k, 2], nxd, nyd, omega, nyc)
            wp.tile_sum(wp.tile(lane))  # the block's barrier
        n = meta[last, 0] * meta[last, 1]
        oc = meta[last, 2]
        for i in range(lane, n, threads):
            z[oc + i] = coarsest_row(inverse, r, oc, i)
        wp.tile_sum(wp.tile(lane))
        for m in range(last - first):
            k = last - 1 - m
            nxu = meta[k, 0]
            nyu = meta[k, 1]
            for f in range(lane, nxu * nyu, threads):
                z[meta[k, 2] + f] = up_cell(f, stencil, meta[k, 3], active, wd, r, meta[k, 2], nxu, nyu, z,
                                            meta[k + 1, 2], meta[k + 1, 1], scale)
            wp.tile_sum(wp.tile(lane))

    SC = (S + 1) // 2  # the half-width of the next coarser level
    WC = (2 * SC + 1) ** 2

    def galerkin_particles(
        order: wp.array(dtype=wp.int32),
        start: wp.array(dtype=wp.int32),
        end: wp.array(dtype=wp.int32),
        cell_of: wp.array(dtype=wp.int32),
        row: wp.array2d(dtype=wp.int32),
        row_count: wp.array(dtype=wp.int32),
        coef: wp.array2d(dtype=Any),
        diag: wp.array(dtype=Any),
        ny: int,
        omega: Any,
        stencil: wp.array2d(dtype=Any),
        wd: wp.array(dtype=Any),
        active: wp.array(dtype=wp.int32),
    ):
        """Level 1 (half-width S) = R A P: cell c sums the rows of its particles, in a local array in the solve's
        precision (faster than a global read-modify-write per neighbour, or one thread per particle and a second pass
        over the cells: bench/NOTES.md).
        A coupling to a cell beyond the stencil (only for positions clamped into the grid) is dropped on both sides,
        which keeps the operator symmetric and diagonally dominant. Empty cells become identity rows (active = 0).
        wd = omega / diagonal."""
        c = wp.tid()
        ci = c / ny
        cj = c - ci * ny
        centre = stencil_index(0, 0, S)
        acc = wp.vector(wd.dtype(0.0), length=wp.static(W))
        for k in range(start[c], end[c]):
            i = order[k]
            acc[centre] = acc[centre] + diag[i]
            for m in range(row_count[i]):
                d = cell_of[row[m, i]]
                di = d / ny
                dx = di - ci
                dy = d - di * ny - cj
                if wp.abs(dx) <= S and wp.abs(dy) <= S:
                    q = stencil_index(dx, dy, S)
                    acc[q] = acc[q] - wd.dtype(coef[m, i])
        for q in range(wp.static(W)):
            stencil[c, q] = stencil.dtype(acc[q])
        a = wd.dtype(stencil[c, centre])
        if end[c] > start[c] and a > wd.dtype(0.0):
            active[c] = 1
            wd[c] = omega / a
        else:  # an identity row, as the cell passes assume for empty cells
            active[c] = 0
            for q in range(wp.static(W)):
                stencil[c, q] = stencil.dtype(0.0)
            stencil[c, centre] = stencil.dtype(1.0)
            wd[c] = omega

    def galerkin_cells(
        fine: wp.array2d(dtype=Any),
        fine_active: wp.array(dtype=wp.int32),
        nxf: int,
        nyf: int,
        ny: int,
        omega: Any,
        stencil: wp.array2d(dtype=Any),
        wd: wp.array(dtype=Any),
        active: wp.array(dtype=wp.int32),
    ):
        """The next level (half-width SC) = R A_k P over the 2 x 2 children of a level of half-width S; children
        visited in a fixed order, their stencils loaded unconditionally (clamped, zeroed off the grid or on empty
        children) and summed in a local array."""
        c = wp.tid()
        ci = c / ny
        cj = c - ci * ny
        acc = wp.vector(wd.dtype(0.0), length=wp.static(WC))
        any_active = int(0)
        for u in range(2):
            for v in range(2):
                fi = 2 * ci + u
                fj = 2 * cj + v
                f = wp.min(fi, nxf - 1) * nyf + wp.min(fj, nyf - 1)
                keep = int(fi < nxf) * int(fj < nyf) * fine_active[f]
                any_active = wp.max(any_active, keep)
                for dx in range(wp.static(-S), wp.static(S + 1)):
                    for dy in range(wp.static(-S), wp.static(S + 1)):
                        a = wp.where(keep == 1, wd.dtype(fine[f, stencil_index(dx, dy, S)]), wd.dtype(0.0))
                        if a != wd.dtype(0.0):
                            q = stencil_index((fi + dx) / 2 - ci, (fj + dy) / 2 - cj, SC)
                            acc[q] = acc[q] + a
        centre = stencil_index(0, 0, SC)
        a = wd.dtype(stencil.dtype(acc[centre]))
        if any_active == 1 and a > wd.dtype(0.0):
            active[c] = 1
            wd[c] = omega / a
            for q in range(wp.static(WC)):
                stencil[c, q] = stencil.dtype(acc[q])
        else:
            active[c] = 0
            for q in range(wp.static(WC)):
                stencil[c, q] = stencil.dtype(0.0)
            stencil[c, centre] = stencil.dtype(1.0)
            wd[c] = omega

    cycle = [wp.kernel(_named(f, f"{f.__name__}_s{S}{tag}")) for f in (down_cells, up_cells, tail_cycle)]
    if setup is not None:
        return LevelKernels(*cycle, setup.galerkin_particles, setup.galerkin_cells)
    return LevelKernels(*cycle, *(wp.kernel(_named(f, f"{f.__name__}_s{S}")) for f in (galerkin_particles,
                                                                                       galerkin_cells)))


_LEVEL_KERNELS: dict[tuple[int, bool], LevelKernels] = {}


def level_kernels_for(s: int, skip_zeros: bool = False) -> LevelKernels:
    """The kernels of half-width s (and the V-cycle's variant, `level_kernels`), built once (s = 1 and 2, the
    shipped levels, at import: a half-width built later adds kernels to this module, which Warp then compiles
    again)."""
    key = (s, skip_zeros)
    if key not in _LEVEL_KERNELS:
        setup = level_kernels_for(s) if skip_zeros else None
        _LEVEL_KERNELS[key] = level_kernels(s, skip_zeros, setup)
    return _LEVEL_KERNELS[key]


for _s in (1, 2):
    for _skip in (False, True):
        level_kernels_for(_s, _skip)


# -- the coarsest level: an exact solve through a dense inverse (setup once per step, a dense matvec per cycle) --
@wp.kernel
def coarsest_factor(stencil: wp.array2d(dtype=Any), active: wp.array(dtype=wp.int32), nx: int, ny: int, s: int,
                    a: wp.array2d(dtype=Any)):
    """One thread: the coarsest operator as a dense matrix (identity rows on empty cells), then its Cholesky factor
    L in place (lower triangle; L L^T = A). A pivot that is not positive (a cell group cut off from every free
    surface) is replaced by the row's diagonal, which keeps the factor symmetric positive definite."""
    n = nx * ny
    for c in range(n):
        for g in range(n):
            a[c, g] = a.dtype(0.0)
        if active[c] == 0:
            a[c, c] = a.dtype(1.0)
        else:
            ci = c / ny
            cj = c - ci * ny
            for dx in range(-s, s + 1):
                for dy in range(-s, s + 1):
                    gi = ci + dx
                    gj = cj + dy
                    if gi >= 0 and gi < nx and gj >= 0 and gj < ny:
                        g = gi * ny + gj
                        if active[g] == 1:
                            a[c, g] = a.dtype(stencil[c, stencil_index(dx, dy, s)])
    for k in range(n):
        d = a[k, k]
        for m in range(k):
            d -= a[k, m] * a[k, m]
        if d <= a.dtype(1.0e-12) * wp.abs(a[k, k]):  # not positive (or all but cancelled)
            d = wp.abs(a[k, k]) + a.dtype(1.0e-30)
        lkk = wp.sqrt(d)
        a[k, k] = lkk
        for i in range(k + 1, n):
            v = a[i, k]
            for m in range(k):
                v -= a[i, m] * a[k, m]
            a[i, k] = v / lkk


@wp.kernel
def coarsest_inverse(factor: wp.array2d(dtype=Any), inverse: wp.array2d(dtype=Any), work: wp.array2d(dtype=Any)):
    """Thread j: column j of A^-1 from the Cholesky factor, L y = e_j then L^T x = y (work row j holds y)."""
    j = wp.tid()
    n = factor.shape[0]
    for i in range(n):
        v = factor.dtype(0.0)
        if i == j:
            v = factor.dtype(1.0)
        for m in range(i):
            v -= factor[i, m] * work[j, m]
        work[j, i] = v / factor[i, i]
    for k in range(n):
        i = n - 1 - k
        v = work[j, i]
        for m in range(i + 1, n):
            v -= factor[m, i] * inverse[m, j]
        inverse[i, j] = v / factor[i, i]


@wp.kernel
def coarsest_apply(inverse: wp.array2d(dtype=Any), r: wp.array(dtype=Any), z: wp.array(dtype=Any)):
    """z = A^-1 r on the coarsest grid, one thread per cell."""
    i = wp.tid()
    z[i] = coarsest_row(inverse, r, 0, i)
