"""Particle shifting (Lind et al. 2012, in MPS form): a small move of each fluid particle away from where its
neighbours crowd, which keeps the arrangement regular without a force. It lets the pressure gradient drop the
pressure-proportional repulsion of eq. (5), which acts on a sheared arrangement like an elastic stiffness
(docs/wave_tank.md, "Dispersion")."""

import warp as wp

from .codes import FLUID, step_dt
from .neighbours import Neighbourhood
from .options import MODULE_OPTIONS
from .weight import Support, weight

wp.set_module_options(MODULE_OPTIONS)


@wp.struct
class Shifting:
    """The shift's parameters: strength A l0 [m], near_surface (the number density below which a support counts as
    cut by the surface), max_shift [m] and minimum_speed [m/s]."""

    strength: float
    near_surface: float
    max_shift: float
    minimum_speed: float


@wp.kernel
def shifting_displacement(nb: Neighbourhood, v: wp.array(dtype=wp.vec3), surface: wp.array(dtype=wp.int32),
                          n: wp.array(dtype=float), support: Support, params: Shifting,
                          clock: wp.array(dtype=wp.vec3), slot: int, shift: wp.array(dtype=wp.vec3)):
    """dr_i = -A l0 max(|v_i|, minimum_speed) dt grad C_i with grad C_i = 2 D/n0 sum r_ij W / |r_ij|^2 (the
    concentration gradient of a uniform C = 1; it points to where the neighbours crowd), strength = A l0,
    support.coefficient = D/n0. F is accumulated in the same neighbour loop (surface.asymmetry gives only |F|). At a surface
    particle or where n_i < near_surface (its support cut by the surface) only the part tangent to the surface is
    kept (the outward normal is -F / |F|, F = sum r_ij W / |r_ij| the asymmetry vector of eq. (12)), so that the
    surface is not pushed outwards. |dr_i| <= max_shift.
    Every neighbour counts (fluid, wall, dummy): a particle too close to a wall moves away from it."""
    i = wp.tid()
    if nb.kind[i] != FLUID:
        shift[i] = wp.vec3(0.0)
        return
    x = nb.x
    xi = x[i]
    s = wp.vec3(0.0)
    f = wp.vec3(0.0)
    for m in range(nb.count[i]):
        j = nb.neighbours[m, i]
        r = x[j] - xi
        d = wp.length(r)
        w = weight(d, support.re, support.weight_kind)
        if w > 0.0:
            s += w / (d * d) * r
            f += w / d * r
    grad_c = 2.0 * support.coefficient * s
    dt = step_dt(clock, slot)
    dr = -params.strength * wp.max(wp.length(v[i]), params.minimum_speed) * dt * grad_c
    g = wp.length(f)
    if (surface[i] == 1 or n[i] < params.near_surface) and g > 0.0:
        # the outward normal from the asymmetry vector of eq. (12) (unit vectors weighted by W): grad C itself
        # weights the nearest neighbours by 1 / r^2 and is the shift's own direction, so it cannot be its normal
        normal = -f / g
        dr = dr - wp.dot(dr, normal) * normal
    length = wp.length(dr)
    if length > params.max_shift:
        dr = dr * (params.max_shift / length)
    shift[i] = dr


@wp.kernel
def apply_shift(kind: wp.array(dtype=wp.int32), shift: wp.array(dtype=wp.vec3), x: wp.array(dtype=wp.vec3)):
    """x += dr, fluid only (the velocity is left as it is: the move is a regularisation, not a flow)."""
    i = wp.tid()
    if kind[i] == FLUID:
        x[i] = x[i] + shift[i]
