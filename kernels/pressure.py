"""Pressure Poisson equation: source terms (9)/(10), the matrix-free operator of (7), pressure post-processing.

The PPE  <lap P>_i = S_i  with the Laplacian (7) is written as  A P = b  with
  (A P)_i = sum_j W_ij (P_i - P_j),   b_i = -S_i / (2D / (n0 lambda)),
over the fluid and wall neighbours j. Surface particles (P = 0, Dirichlet) and dummies are identity rows
with b = 0; dropping them leaves A symmetric positive definite. Each row keeps only its unknown
neighbours, compactly, so the matvec reads nothing it does not need.
"""

from typing import Any

import warp as wp

from .codes import DUMMY, SOURCE_MIXED, carries_pressure, step_dt
from .neighbours import Neighbourhood
from .options import MODULE_OPTIONS
from .weight import Support, weight

wp.set_module_options(MODULE_OPTIONS)


@wp.func
def is_unknown(kind: int, surface: int) -> bool:
    return carries_pressure(kind) and surface == 0


@wp.kernel
def assemble(
    nb: Neighbourhood,
    surface: wp.array(dtype=wp.int32),
    support: Support,
    n0: float,
    air: int,
    row: wp.array2d(dtype=wp.int32),
    row_count: wp.array(dtype=wp.int32),
    coef: wp.array2d(dtype=Any),
    diag: wp.array(dtype=Any),
):
    """Row i of A: diag_i = sum_j W_ij over fluid and wall neighbours within re; the unknown neighbours j
    (off the surface) and their W_ij listed compactly in row/coef. Identity rows off the unknowns.
    air = 1: the part of the support that no particle fills, n0 - sum_j W_ij over every kind, is air beyond
    the free surface and enters as neighbours at P = 0 (it adds to the diagonal only); walls are complete
    with their dummy layers, so only a free surface leaves such a gap. support: the Laplacian's radius and weight
    (its coefficient unused); n0: the number density at that radius."""
    i = wp.tid()
    x = nb.x
    kind = nb.kind
    n = int(0)
    s = diag.dtype(0.0)
    if is_unknown(kind[i], surface[i]):
        xi = x[i]
        total = float(0.0)
        for m in range(nb.count[i]):
            j = nb.neighbours[m, i]
            w = weight(wp.length(x[j] - xi), support.re, support.weight_kind)
            total += w
            if carries_pressure(kind[j]):
                if w > 0.0:
                    s += diag.dtype(w)
                    if surface[j] == 0:
                        row[n, i] = j
                        coef[n, i] = coef.dtype(w)
                        n += 1
        if air == 1:
            s += diag.dtype(wp.max(n0 - total, 0.0))
    row_count[i] = n
    if s > diag.dtype(0.0):
        diag[i] = s
    else:
        diag[i] = diag.dtype(1.0)


@wp.kernel
def source(
    kind: wp.array(dtype=wp.int32),
    surface: wp.array(dtype=wp.int32),
    n: wp.array(dtype=float),
    div: wp.array(dtype=float),
    source_kind: int,
    compression_only: int,
    gamma: float,
    rho: float,
    clock: wp.array(dtype=wp.vec3),
    slot: int,
    n0: float,
    laplacian_coefficient: float,
    b: wp.array(dtype=Any),
):
    """b_i = -S_i / (2D/(n0 lambda)) with S from eq. (9) (density) or eq. (10) (mixed); 0 off the unknowns.
    compression_only = 1: the density term counts n > n0 only (ppe.density_term = 'compression')."""
    i = wp.tid()
    if not is_unknown(kind[i], surface[i]):
        b[i] = b.dtype(0.0)
        return
    compression = (n[i] - n0) / n0
    if compression_only != 0:  # a support cut by the free surface reads n < n0 without the water having expanded
        compression = wp.max(compression, 0.0)
    dt = step_dt(clock, slot)
    s = float(0.0)
    if source_kind == SOURCE_MIXED:
        s = (1.0 - gamma) * rho / dt * div[i] - gamma * rho / (dt * dt) * compression
    else:
        s = -rho / (dt * dt) * compression
    b[i] = b.dtype(-s / laplacian_coefficient)


def _matvec_kernel(rows_contiguous: bool):
    """The PPE matvec for one layout of `assemble`'s columns, read flat (mps_warp/physics/neighbours.py
    `flat_view`): rows_contiguous (the CPU's layout, where one thread walks its row) puts entry m of row i at
    i stride + m; otherwise (CUDA's, where consecutive threads read consecutive addresses) at m stride + i. The
    unit stride known when the kernel is built made the CPU's matvec a quarter faster than a two-dimensional index
    (bench/NOTES.md)."""

    def matvec(
        row: wp.array(dtype=wp.int32),
        row_count: wp.array(dtype=wp.int32),
        coef: wp.array(dtype=Any),
        stride: int,
        diag: wp.array(dtype=Any),
        x: wp.array(dtype=Any),
        y: wp.array(dtype=Any),
        alpha: Any,
        beta: Any,
        z: wp.array(dtype=Any),
    ):
        """z = alpha A x + beta y, (A x)_i = diag_i x_i - sum_j W_ij x_j over the unknown neighbours of row i (the
        weights may be stored in a narrower type than x: they are float32 values, see mps_warp/pressure.py). The sum
        runs as two partial sums, the row's even and odd entries, so that consecutive entries do not wait for each
        other's addition (a fixed order: the same values on every launch and in either layout)."""
        i = wp.tid()
        n = row_count[i]
        first = i
        step = stride
        if wp.static(rows_contiguous):
            first = i * stride
            step = 1
        even = x.dtype(0.0)
        odd = x.dtype(0.0)
        for k in range(n // 2):
            m = first + 2 * k * step
            even += x.dtype(coef[m]) * x[row[m]]
            odd += x.dtype(coef[m + step]) * x[row[m + step]]
        if n % 2 == 1:
            m = first + (n - 1) * step
            even += x.dtype(coef[m]) * x[row[m]]
        z[i] = alpha * (diag[i] * x[i] - (even + odd)) + beta * y[i]

    matvec.__name__ = matvec.__qualname__ = "matvec_rows" if rows_contiguous else "matvec"
    return wp.kernel(matvec)


matvec = _matvec_kernel(False)
matvec_rows = _matvec_kernel(True)


@wp.kernel
def warm_start(
    kind: wp.array(dtype=wp.int32),
    surface: wp.array(dtype=wp.int32),
    p: wp.array(dtype=float),
    x: wp.array(dtype=Any),
):
    """Initial guess: last step's pressure on the unknowns, exactly zero elsewhere (CG keeps those rows zero)."""
    i = wp.tid()
    if is_unknown(kind[i], surface[i]):
        x[i] = x.dtype(p[i])
    else:
        x[i] = x.dtype(0.0)


@wp.kernel
def store_pressure(x: wp.array(dtype=Any), clamp_negative: int, p: wp.array(dtype=float)):
    """Pressure from the solution; negative values set to zero when clamp_negative is 1."""
    i = wp.tid()
    value = float(x[i])
    if clamp_negative == 1:
        value = wp.max(value, 0.0)
    p[i] = value


@wp.kernel
def copy_dummy_pressure(kind: wp.array(dtype=wp.int32), parent: wp.array(dtype=wp.int32), x: wp.array(dtype=wp.vec3),
                        rho_g: wp.vec3, p: wp.array(dtype=float)):
    """A dummy particle takes the pressure of its parent wall particle, plus rho g . (x_dummy - x_wall): zero for
    walls.dummy_pressure = 'wall', the hydrostatic increase over the distance between them for 'hydrostatic'."""
    i = wp.tid()
    if kind[i] == DUMMY:
        j = parent[i]
        p[i] = p[j] + wp.dot(rho_g, x[i] - x[j])
