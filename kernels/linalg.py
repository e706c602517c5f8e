"""Vector kernels of the preconditioned conjugate-gradient solver (mps_warp/cg.py).

Scalars live on the device so that the iteration needs no host synchronisation:
`dots` holds the reductions and `flags` the loop state, indexed by the constants below.

Dot products are our own (`dot_tiles`, `sum_tiles`): they allocate nothing, so the whole solve can be
captured in a CUDA graph (wp.utils.array_inner allocates, which a conditional graph body refuses), and they
sum in a fixed order, so a solve is deterministic run to run. Each block of the first pass sums one tile of
products; later passes sum the tiles of partial sums down to one value (two passes up to DOT_TILE^2 elements).
One pass can compute two dot products a.b and a.c that share a.
"""

from typing import Any

import warp as wp

from .options import MODULE_OPTIONS

wp.set_module_options(MODULE_OPTIONS)

# dots[...]
BB = wp.constant(0)  # b.b
RZ = wp.constant(1)  # r.z of the current iteration
RZ_NEW = wp.constant(2)  # r.z after the update; RR must follow it (one fused pass computes both)
RR = wp.constant(3)  # r.r (recursive inside the loop, true after a restart)
PAP = wp.constant(4)  # p.Ap
N_DOTS = 5

# flags[...]
OUTER = wp.constant(0)  # 1 while the true residual is above tolerance and iterations remain
INNER = wp.constant(1)  # 1 while the recursive residual is above tolerance and iterations remain
ITERATIONS = wp.constant(2)
ZERO_RHS = wp.constant(3)  # b == 0: the solution is zero
N_FLAGS = 4


# Elements per block of a dot product's pass (and partial sums per block of the later passes). A block's
# threads load a tile and sum it in a fixed tree (wp.tile_sum), so consecutive threads read consecutive
# addresses and every thread has several loads in flight.
DOT_TILE = wp.constant(1024)


@wp.kernel
def dot_tiles(a: wp.array(dtype=Any), b: wp.array(dtype=Any), out: wp.array(dtype=Any), offset: int):
    """Block k: out[offset + k] = sum of a[m] b[m] over the k-th tile of DOT_TILE elements (zeros past the end)."""
    k = wp.tid()
    ta = wp.tile_load(a, shape=DOT_TILE, offset=k * DOT_TILE)
    tb = wp.tile_load(b, shape=DOT_TILE, offset=k * DOT_TILE)
    wp.tile_store(out, wp.tile_sum(wp.tile_map(wp.mul, ta, tb)), offset=offset + k)


@wp.kernel
def dot_tiles_pair(
    a: wp.array(dtype=Any),
    b: wp.array(dtype=Any),
    c: wp.array(dtype=Any),
    out: wp.array(dtype=Any),
    offset: int,
    stride: int,
):
    """Block k: out[offset + k] = a.b and out[offset + stride + k] = a.c over the k-th tile (a read once)."""
    k = wp.tid()
    ta = wp.tile_load(a, shape=DOT_TILE, offset=k * DOT_TILE)
    tb = wp.tile_load(b, shape=DOT_TILE, offset=k * DOT_TILE)
    tc = wp.tile_load(c, shape=DOT_TILE, offset=k * DOT_TILE)
    wp.tile_store(out, wp.tile_sum(wp.tile_map(wp.mul, ta, tb)), offset=offset + k)
    wp.tile_store(out, wp.tile_sum(wp.tile_map(wp.mul, ta, tc)), offset=offset + stride + k)


@wp.func
def add_product(z: Any, w: Any, t: Any):
    return z + w * t


@wp.kernel
def add_scaled_dot_pair(
    wd: wp.array(dtype=Any),
    t: wp.array(dtype=Any),
    z: wp.array(dtype=Any),
    r: wp.array(dtype=Any),
    out: wp.array(dtype=Any),
    offset: int,
    stride: int,
):
    """Block k, over its tile: z += wd t (the V-cycle's last sweep, kernels/multigrid.py `add_scaled`), stored; then
    out[offset + k] = r.z and out[offset + stride + k] = r.r, as `dot_tiles_pair(r, z, r)` (one pass instead of two)."""
    k = wp.tid()
    tz = wp.tile_map(add_product, wp.tile_load(z, shape=DOT_TILE, offset=k * DOT_TILE),
                     wp.tile_load(wd, shape=DOT_TILE, offset=k * DOT_TILE),
                     wp.tile_load(t, shape=DOT_TILE, offset=k * DOT_TILE))
    wp.tile_store(z, tz, offset=k * DOT_TILE)
    tr = wp.tile_load(r, shape=DOT_TILE, offset=k * DOT_TILE)
    wp.tile_store(out, wp.tile_sum(wp.tile_map(wp.mul, tr, tz)), offset=offset + k)
    wp.tile_store(out, wp.tile_sum(wp.tile_map(wp.mul, tr, tr)), offset=offset + stride + k)


@wp.kernel
def sum_tiles(src: wp.array(dtype=Any), src_stride: int, out: wp.array(dtype=Any), offset: int, stride: int):
    """Block (row, k): out[offset + row stride + k] = the sum of the k-th tile of row `row` of src (rows of
    src_stride entries, a multiple of DOT_TILE, zero past the partial sums they hold)."""
    row, k = wp.tid()
    t = wp.tile_load(src, shape=DOT_TILE, offset=row * src_stride + k * DOT_TILE)
    wp.tile_store(out, wp.tile_sum(t), offset=offset + row * stride + k)


@wp.kernel
def jacobi_restart(
    r: wp.array(dtype=Any), diag: wp.array(dtype=Any), z: wp.array(dtype=Any), p: wp.array(dtype=Any)
):
    """z = D^-1 r, p = z."""
    i = wp.tid()
    zi = r[i] / diag[i]
    z[i] = zi
    p[i] = zi


@wp.func
def step_length(dots: wp.array(dtype=Any)):
    """alpha = r.z / p.Ap (0 when p.Ap is 0)."""
    pap = dots[PAP]
    alpha = dots.dtype(0.0)
    if pap != dots.dtype(0.0):
        alpha = dots[RZ] / pap
    return alpha


@wp.kernel
def update_solution(
    dots: wp.array(dtype=Any),
    p: wp.array(dtype=Any),
    ap: wp.array(dtype=Any),
    diag: wp.array(dtype=Any),
    x: wp.array(dtype=Any),
    r: wp.array(dtype=Any),
    z: wp.array(dtype=Any),
):
    """alpha = r.z / p.Ap; x += alpha p; r -= alpha Ap; z = D^-1 r."""
    i = wp.tid()
    alpha = step_length(dots)
    x[i] = x[i] + alpha * p[i]
    ri = r[i] - alpha * ap[i]
    r[i] = ri
    z[i] = ri / diag[i]


@wp.kernel
def copy(src: wp.array(dtype=Any), dst: wp.array(dtype=Any)):
    """dst = src (p = z after a restart with a general preconditioner)."""
    i = wp.tid()
    dst[i] = src[i]


@wp.kernel
def update_solution_residual(
    dots: wp.array(dtype=Any), p: wp.array(dtype=Any), ap: wp.array(dtype=Any), x: wp.array(dtype=Any),
    r: wp.array(dtype=Any),
):
    """alpha = r.z / p.Ap; x += alpha p; r -= alpha Ap (z = M r follows, from a preconditioner object)."""
    i = wp.tid()
    alpha = step_length(dots)
    x[i] = x[i] + alpha * p[i]
    r[i] = r[i] - alpha * ap[i]


@wp.kernel
def update_solution_residual_scaled(
    dots: wp.array(dtype=Any), p: wp.array(dtype=Any), ap: wp.array(dtype=Any), x: wp.array(dtype=Any),
    r: wp.array(dtype=Any), wd: wp.array(dtype=Any), z: wp.array(dtype=Any),
):
    """As `update_solution_residual`, and z = wd r: the first sweep of the multigrid's V-cycle (kernels/multigrid.py
    `scale_by`) in the same pass."""
    i = wp.tid()
    alpha = step_length(dots)
    x[i] = x[i] + alpha * p[i]
    ri = r[i] - alpha * ap[i]
    r[i] = ri
    z[i] = wd[i] * ri


@wp.kernel
def update_direction(dots: wp.array(dtype=Any), z: wp.array(dtype=Any), p: wp.array(dtype=Any)):
    """beta = r.z(new) / r.z(old); p = z + beta p."""
    i = wp.tid()
    rz = dots[RZ]
    beta = dots.dtype(0.0)
    if rz != dots.dtype(0.0):
        beta = dots[RZ_NEW] / rz
    p[i] = z[i] + beta * p[i]


@wp.kernel
def advance(dots: wp.array(dtype=Any), flags: wp.array(dtype=wp.int32), tol2: Any, maxiter: int):
    """One thread: shift r.z, count the iteration, decide whether the inner loop goes on."""
    dots[RZ] = dots[RZ_NEW]
    it = flags[ITERATIONS] + 1
    flags[ITERATIONS] = it
    go = int(0)
    if dots[RR] > tol2 * dots[BB] and it < maxiter:
        go = 1
    flags[INNER] = go


@wp.kernel
def begin(flags: wp.array(dtype=wp.int32)):
    """One thread: reset the loop state before a solve."""
    flags[OUTER] = 1
    flags[INNER] = 0
    flags[ITERATIONS] = 0
    flags[ZERO_RHS] = 0


@wp.kernel
def check_true_residual(dots: wp.array(dtype=Any), flags: wp.array(dtype=wp.int32), tol2: Any, maxiter: int):
    """One thread, after r = b - A x was recomputed: iterate again only if the true residual is too large."""
    if dots[BB] == dots.dtype(0.0):
        flags[ZERO_RHS] = 1
        flags[OUTER] = 0
        flags[INNER] = 0
        return
    go = int(0)
    if dots[RR] > tol2 * dots[BB] and flags[ITERATIONS] < maxiter:
        go = 1
    flags[OUTER] = go
    flags[INNER] = go


@wp.kernel
def zero_if_flagged(flags: wp.array(dtype=wp.int32), x: wp.array(dtype=Any)):
    """x = 0 when the right-hand side was zero."""
    i = wp.tid()
    if flags[ZERO_RHS] == 1:
        x[i] = x.dtype(0.0)
