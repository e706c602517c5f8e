"""MPS differential operators: gradient (5), divergence, Laplacian (7)."""

import warp as wp

from .codes import (CORRECTION_ALL, CORRECTION_NONE, CORRECTION_SURFACE, DUMMY, FLUID, GRADIENT_CAPPED,
                    GRADIENT_DIFFERENCE, GRADIENT_SYMMETRIC, GRADIENT_SYMMETRIC_RELATIVE)
from .neighbours import Neighbourhood
from .weight import Support, weight
from .options import MODULE_OPTIONS

wp.set_module_options(MODULE_OPTIONS)


@wp.kernel
def viscous_acceleration(nb: Neighbourhood, v: wp.array(dtype=wp.vec3), support: Support,
                         acc: wp.array(dtype=wp.vec3)):
    """nu <lap v>_i by eq. (7), support.coefficient = nu 2D/(n0 lambda); walls and dummies give no slip. Fluid only."""
    i = wp.tid()
    if nb.kind[i] != FLUID:
        acc[i] = wp.vec3(0.0)
        return
    x = nb.x
    xi = x[i]
    vi = v[i]
    s = wp.vec3(0.0)
    for m in range(nb.count[i]):
        j = nb.neighbours[m, i]
        s += (v[j] - vi) * weight(wp.length(x[j] - xi), support.re, support.weight_kind)
    acc[i] = support.coefficient * s


@wp.kernel
def velocity_divergence(nb: Neighbourhood, v: wp.array(dtype=wp.vec3), support: Support,
                        div: wp.array(dtype=float)):
    """<div v>_i = D/n0 sum (v_j - v_i).r_ij/|r_ij|^2 W, support.coefficient = D/n0; every kind contributes.
    Dummy particles' own divergence is 0 (they have no PPE row, the only reader)."""
    i = wp.tid()
    if nb.kind[i] == DUMMY:
        div[i] = 0.0
        return
    x = nb.x
    xi = x[i]
    vi = v[i]
    s = float(0.0)
    for m in range(nb.count[i]):
        j = nb.neighbours[m, i]
        r = x[j] - xi
        d = wp.length(r)
        w = weight(d, support.re, support.weight_kind)
        if w > 0.0:
            s += wp.dot(v[j] - vi, r) / (d * d) * w
    div[i] = support.coefficient * s


@wp.struct
class GradientScheme:
    """How the pressure gradient is formed: form (codes.GRADIENTS), dummies_have_pressure (1: dummies enter with
    their copied pressure, 0: skipped), corrected (codes.CORRECTIONS) and cap (P_cap of the capped form [Pa])."""

    form: int
    dummies_have_pressure: int
    corrected: int
    cap: float


@wp.kernel
def pressure_gradient(nb: Neighbourhood, p: wp.array(dtype=float), surface: wp.array(dtype=wp.int32),
                      support: Support, scheme: GradientScheme, grad: wp.array(dtype=wp.vec3)):
    """<grad P>_i = D/n0 sum (P_j + P_ref) r_ij/|r_ij|^2 W, support.coefficient = D/n0, fluid rows only.
    Symmetric form, eq. (5): P_ref = P_i. Minimum form: P_ref = -min(P_i, P_j over the neighbours within re).
    Symmetric-relative form: P_ref = P_i - 2 min(...), eq. (5) applied to P - min P, zero for a constant field.
    Capped form: P_ref = -P_i + 2 min(P_i, cap): eq. (5) itself where P_i <= cap (near the free surface), below it
    the difference form plus a repulsion 2 cap sum r_ij W / |r_ij|^2 that no longer grows with the depth.
    Difference form: P_ref = -P_i, no repulsion (zero for a uniform pressure in any arrangement); wall and dummy
    particles at P <= 0 (dry walls above the water) are left out, as their P_j - P_i would pull the fluid in.
    corrected = CORRECTION_ALL: D/n0 is replaced by the inverse of C = sum r_ij r_ij^T / |r_ij|^2 W (first-order
    correction, exact for linear fields in any neighbourhood that spans the plane; D/n0 kept where C is near
    singular); CORRECTION_SURFACE: the same only where surface[i] = 1 (P_i = 0 imposed).
    Dummy particles enter with their copied pressure when dummies_have_pressure is 1, else they are skipped."""
    i = wp.tid()
    x = nb.x
    kind = nb.kind
    neighbours = nb.neighbours
    count = nb.count
    re = support.re
    weight_kind = support.weight_kind
    form = scheme.form
    dummies_have_pressure = scheme.dummies_have_pressure
    if kind[i] != FLUID:
        grad[i] = wp.vec3(0.0)
        return
    xi = x[i]
    p_ref = p[i]
    if form == GRADIENT_CAPPED:
        p_ref = -p[i] + 2.0 * wp.min(p[i], scheme.cap)
    elif form == GRADIENT_DIFFERENCE:
        p_ref = -p[i]
    elif form != GRADIENT_SYMMETRIC:
        p_min = p[i]
        for m in range(count[i]):
            j = neighbours[m, i]
            if (kind[j] != DUMMY or dummies_have_pressure == 1) and wp.length(x[j] - xi) < re:
                p_min = wp.min(p_min, p[j])
        p_ref = -p_min
        if form == GRADIENT_SYMMETRIC_RELATIVE:
            p_ref = p[i] - 2.0 * p_min
    s = wp.vec3(0.0)
    c = wp.mat33(0.0)
    corrected = scheme.corrected
    for m in range(count[i]):
        j = neighbours[m, i]
        if kind[j] == DUMMY and dummies_have_pressure == 0:
            continue
        r = x[j] - xi
        d = wp.length(r)
        w = weight(d, re, weight_kind)
        if w > 0.0:
            if form == GRADIENT_DIFFERENCE and kind[j] != FLUID and p[j] <= 0.0:
                continue  # a dry wall (P = 0 above the water) would pull the fluid in
            s += (p[j] + p_ref) / (d * d) * w * r
            if corrected != CORRECTION_NONE:  # C is read only by the correction
                c += wp.outer(r, r) * (w / (d * d))
    grad[i] = support.coefficient * s
    if corrected == CORRECTION_ALL or (corrected == CORRECTION_SURFACE and surface[i] == 1):
        if c[2, 2] == 0.0:
            c[2, 2] = 1.0  # 2D: the plane's normal
        trace = c[0, 0] + c[1, 1] + c[2, 2]
        if wp.determinant(c) > 1.0e-3 * trace * trace * trace / 27.0:
            grad[i] = wp.inverse(c) * s


@wp.kernel
def scalar_laplacian(nb: Neighbourhood, phi: wp.array(dtype=float), support: Support, lap: wp.array(dtype=float)):
    """Eq. (7): <lap phi>_i = 2D/(n0 lambda) sum (phi_j - phi_i) W, support.coefficient = 2D/(n0 lambda)."""
    i = wp.tid()
    x = nb.x
    xi = x[i]
    phii = phi[i]
    s = float(0.0)
    for m in range(nb.count[i]):
        j = nb.neighbours[m, i]
        s += (phi[j] - phii) * weight(wp.length(x[j] - xi), support.re, support.weight_kind)
    lap[i] = support.coefficient * s
