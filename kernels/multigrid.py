"""Aggregation multigrid for the PPE (mps_warp/multigrid.py): setup and V-cycle kernels.

Level 0 is the particles (the matrix-free PPE operator of kernels/pressure.py); level 1 is a Cartesian grid
of square cells over the domain, each unknown particle aggregated into the cell holding it; level k + 1
aggregates 2 x 2 cells of level k. Prolongation is piecewise constant, restriction its transpose, and the
coarse operators are Galerkin products R A P stored as dense stencils: `stencil[c, (dx + s) (2 s + 1) + dy + s]`
couples cell c = i ny + j to cell (i + dx, j + dy). Every sum is a gather in a fixed order (particles of a cell
in sorted order, children of a cell in a fixed order), so the result does not depend on thread scheduling.
"""

from typing import Any

import warp as wp

from .pressure import is_unknown

wp.set_module_options({"enable_backward": False})


@wp.func
def stencil_index(dx: int, dy: int, s: int) -> int:
    return (dx + s) * (2 * s + 1) + dy + s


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


@wp.kernel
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
    s: int,
    omega: Any,
    stencil: wp.array2d(dtype=Any),
    wd: wp.array(dtype=Any),
    active: wp.array(dtype=wp.int32),
):
    """Level 1 = R A P: cell c sums the rows of its particles. A coupling to a cell beyond the stencil (only
    for positions clamped into the grid) is dropped on both sides, which keeps the operator symmetric and
    diagonally dominant. Empty cells become identity rows (active = 0). wd = omega / diagonal."""
    c = wp.tid()
    width = stencil.shape[1]
    for m in range(width):
        stencil[c, m] = stencil.dtype(0.0)
    ci = c / ny
    cj = c - ci * ny
    centre = stencil_index(0, 0, s)
    for k in range(start[c], end[c]):
        i = order[k]
        stencil[c, centre] = stencil[c, centre] + diag[i]
        for m in range(row_count[i]):
            d = cell_of[row[m, i]]
            di = d / ny
            dx = di - ci
            dy = d - di * ny - cj
            if wp.abs(dx) <= s and wp.abs(dy) <= s:
                q = stencil_index(dx, dy, s)
                stencil[c, q] = stencil[c, q] - stencil.dtype(coef[m, i])
    a = stencil[c, centre]
    if end[c] > start[c] and a > stencil.dtype(0.0):
        active[c] = 1
        wd[c] = omega / a
    else:
        active[c] = 0
        stencil[c, centre] = stencil.dtype(1.0)
        wd[c] = omega


@wp.kernel
def galerkin_cells(
    fine: wp.array2d(dtype=Any),
    fine_active: wp.array(dtype=wp.int32),
    nxf: int,
    nyf: int,
    sf: int,
    ny: int,
    s: int,
    omega: Any,
    stencil: wp.array2d(dtype=Any),
    wd: wp.array(dtype=Any),
    active: wp.array(dtype=wp.int32),
):
    """Level k + 1 = R A_k P over 2 x 2 children; children visited in a fixed order."""
    c = wp.tid()
    width = stencil.shape[1]
    for m in range(width):
        stencil[c, m] = stencil.dtype(0.0)
    ci = c / ny
    cj = c - ci * ny
    any_active = int(0)
    for u in range(2):
        for v in range(2):
            fi = 2 * ci + u
            fj = 2 * cj + v
            if fi < nxf and fj < nyf:
                f = fi * nyf + fj
                if fine_active[f] == 1:
                    any_active = 1
                    for dx in range(-sf, sf + 1):
                        for dy in range(-sf, sf + 1):
                            a = fine[f, stencil_index(dx, dy, sf)]
                            if a != fine.dtype(0.0):
                                q = stencil_index((fi + dx) / 2 - ci, (fj + dy) / 2 - cj, s)
                                stencil[c, q] = stencil[c, q] + a
    centre = stencil_index(0, 0, s)
    a = stencil[c, centre]
    if any_active == 1 and a > stencil.dtype(0.0):
        active[c] = 1
        wd[c] = omega / a
    else:
        active[c] = 0
        for m in range(width):
            stencil[c, m] = stencil.dtype(0.0)
        stencil[c, centre] = stencil.dtype(1.0)
        wd[c] = omega


# -- V-cycle -------------------------------------------------------------------------------------------
# Down: one damped-Jacobi sweep from zero (z = omega D^-1 r), its residual t = r - A z, restricted. Up:
# z += c P e (the coarse correction e, scaled by c), its residual t = r - A z, and z += omega D^-1 t.
# On the particles these are separate passes around the PPE matvec (kernels/pressure.py: fusing them, which
# gathers three arrays per neighbour instead of one, was slower on the CPU: 0.29 + 0.42 ms against
# 0.24 + 0.26 ms per cycle at 2,192 particles). On the cell levels each direction is one fused pass that
# recomputes the pre-smoothed z where it is needed.
@wp.kernel
def inverse_diagonal(r: wp.array(dtype=Any), diag: wp.array(dtype=Any), z: wp.array(dtype=Any)):
    """z = D^-1 r (the Jacobi preconditioner as an object)."""
    i = wp.tid()
    z[i] = r[i] / diag[i]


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


@wp.func
def cell_residual_of_jacobi(stencil: wp.array2d(dtype=Any), active: wp.array(dtype=wp.int32), ny: int, s: int,
                            f: int, r: wp.array(dtype=Any), wd: wp.array(dtype=Any), omega: Any):
    """(r - A z)_f with z = omega D^-1 r on a cell level (empty cells are identity rows)."""
    if active[f] == 0:
        return r[f] - omega * r[f]
    fi = f / ny
    fj = f - fi * ny
    acc = r[f]
    for dx in range(-s, s + 1):
        base = (fi + dx) * ny + fj
        for dy in range(-s, s + 1):
            a = stencil[f, stencil_index(dx, dy, s)]
            if a != stencil.dtype(0.0):
                g = base + dy
                acc -= a * wd[g] * r[g]
    return acc


@wp.kernel
def down_cells(
    stencil: wp.array2d(dtype=Any),
    active: wp.array(dtype=wp.int32),
    wd: wp.array(dtype=Any),
    nxf: int,
    nyf: int,
    s: int,
    omega: Any,
    r: wp.array(dtype=Any),
    ny: int,
    rc: wp.array(dtype=Any),
):
    """rc = R (r - A z), z = omega D^-1 r: coarse cell c sums the residuals of its active children."""
    c = wp.tid()
    ci = c / ny
    cj = c - ci * ny
    acc = rc.dtype(0.0)
    for u in range(2):
        for v in range(2):
            fi = 2 * ci + u
            fj = 2 * cj + v
            if fi < nxf and fj < nyf:
                f = fi * nyf + fj
                if active[f] == 1:
                    acc += cell_residual_of_jacobi(stencil, active, nyf, s, f, r, wd, omega)
    rc[c] = acc


@wp.func
def smoothed_cell(g: int, active: wp.array(dtype=wp.int32), r: wp.array(dtype=Any), wd: wp.array(dtype=Any),
                  nyf: int, e: wp.array(dtype=Any), ny: int, scale: Any):
    """omega r_g / diag_g + scale e[parent of g] (no correction on empty cells)."""
    zg = wd[g] * r[g]
    if active[g] == 1:
        gi = g / nyf
        zg += scale * e[(gi / 2) * ny + (g - gi * nyf) / 2]
    return zg


@wp.kernel
def up_cells(
    stencil: wp.array2d(dtype=Any),
    active: wp.array(dtype=wp.int32),
    wd: wp.array(dtype=Any),
    nyf: int,
    s: int,
    e: wp.array(dtype=Any),
    ny: int,
    scale: Any,
    r: wp.array(dtype=Any),
    z: wp.array(dtype=Any),
):
    """z = y + omega D^-1 (r - A y), y = omega D^-1 r + scale P e (wd = omega / diag), on a cell level."""
    f = wp.tid()
    yf = smoothed_cell(f, active, r, wd, nyf, e, ny, scale)
    acc = r[f]
    if active[f] == 0:
        acc -= yf
    else:
        fi = f / nyf
        fj = f - fi * nyf
        for dx in range(-s, s + 1):
            base = (fi + dx) * nyf + fj
            for dy in range(-s, s + 1):
                a = stencil[f, stencil_index(dx, dy, s)]
                if a != stencil.dtype(0.0):
                    acc -= a * smoothed_cell(base + dy, active, r, wd, nyf, e, ny, scale)
    z[f] = yf + wd[f] * acc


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
                            a[c, g] = stencil[c, stencil_index(dx, dy, s)]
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
    """z = A^-1 r on the coarsest grid, one thread per cell (a fixed-order sum)."""
    i = wp.tid()
    acc = z.dtype(0.0)
    for j in range(r.shape[0]):
        acc += inverse[i, j] * r[j]
    z[i] = acc
