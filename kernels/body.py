"""Rigid bodies made of particles: placing them at the body's pose, and the fluid's force on each of them."""

import warp as wp

from .codes import DUMMY, FLUID
from .neighbours import Neighbourhood
from .weight import Support, weight

wp.set_module_options({"enable_backward": False})


@wp.kernel
def place_body(
    index: wp.array(dtype=wp.int32),
    rest: wp.array(dtype=wp.vec3),
    step_values: wp.array(dtype=wp.vec3),
    slot: int,
    x: wp.array(dtype=wp.vec3),
    v: wp.array(dtype=wp.vec3),
):
    """Body particle k (particle index[k]): x = cog + R(angle) rest[k], v = velocity + omega e_z x (x - cog), with
    (cog x, cog y, angle) = step_values[slot] and (velocity x, velocity y, omega) = step_values[slot + 1]."""
    k = wp.tid()
    i = index[k]
    r = rest[k]
    pose = step_values[slot]
    rate = step_values[slot + 1]
    cog = wp.vec3(pose[0], pose[1], 0.0)
    angle = pose[2]
    velocity = wp.vec3(rate[0], rate[1], 0.0)
    omega = rate[2]
    c = wp.cos(angle)
    s = wp.sin(angle)
    arm = wp.vec3(c * r[0] - s * r[1], s * r[0] + c * r[1], 0.0)
    x[i] = cog + arm
    v[i] = velocity + wp.vec3(-omega * arm[1], omega * arm[0], 0.0)


@wp.kernel
def fluid_force_on_body(index: wp.array(dtype=wp.int32), nb: Neighbourhood, v: wp.array(dtype=wp.vec3),
                        p: wp.array(dtype=float), pressure: Support, viscous: Support, dummies_have_pressure: int,
                        step_values: wp.array(dtype=wp.vec3), slot: int, force: wp.array(dtype=wp.vec3),
                        torque: wp.array(dtype=wp.vec2)):
    """The force of every fluid neighbour i on body particle j = index[k], pair by pair, as eq. (5) and the
    viscous term (7) give it (the reaction of what they give the fluid particle):
      pressure: + V0 D/n0 (P_j + P_i) (x_j - x_i) W / |x_j - x_i|^2    (pressure: re_gradient, coefficient V0 D/n0)
      viscous:  - rho V0 nu 2D/(n0 lambda) (v_j - v_i) W               (viscous: re_laplacian, its coefficient; 0 if
                                                                        inviscid)
    With the symmetric gradient (5) the fluid feels exactly the opposite. The other gradient forms do not
    conserve momentum pair by pair (they drop the uniform part of P), so the body force is always taken from
    eq. (5): measured on a half-immersed box, the reaction of the symmetric-relative form carried a fifth of
    the buoyancy, eq. (5) 90 % of it at 5 particles of draft (docs/bodies.md).
    force[k] is their sum; torque[k] = ((x_j - cog) x f_pressure, (x_j - cog) x f_total) about the body's cog,
    (cog x, cog y) = step_values[slot]."""
    k = wp.tid()
    pose = step_values[slot]
    cog = wp.vec3(pose[0], pose[1], 0.0)
    j = index[k]
    fp = wp.vec3(0.0)
    fv = wp.vec3(0.0)
    x = nb.x
    kind = nb.kind
    in_gradient = kind[j] != DUMMY or dummies_have_pressure == 1
    xj = x[j]
    for m in range(nb.count[j]):
        i = nb.neighbours[m, j]
        if kind[i] != FLUID:
            continue
        r = xj - x[i]
        d = wp.length(r)
        w = weight(d, pressure.re, pressure.weight_kind)
        if w > 0.0 and in_gradient:
            fp += pressure.coefficient * (p[j] + p[i]) * w / (d * d) * r
        if viscous.coefficient > 0.0:
            fv -= viscous.coefficient * weight(d, viscous.re, viscous.weight_kind) * (v[j] - v[i])
    arm = xj - cog
    force[k] = fp + fv
    total = fp + fv
    torque[k] = wp.vec2(arm[0] * fp[1] - arm[1] * fp[0], arm[0] * total[1] - arm[1] * total[0])
