"""Rigid bodies made of particles: placing them at the body's pose, and the fluid's force on each of them."""

import warp as wp

from .codes import DUMMY, FLUID
from .neighbours import Neighbourhood
from .options import MODULE_OPTIONS
from .weight import Support, weight

wp.set_module_options(MODULE_OPTIONS)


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
    With the symmetric gradient (5) the fluid feels exactly the opposite ([[body]].pressure_force = 'pair'). The
    other gradient forms do not conserve momentum pair by pair (they drop the uniform part of P), so neither their
    reaction nor this sum is the force the fluid feels; with them the body takes the hull's pressure integral
    (`hull_force_on_body`, docs/bodies.md).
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


@wp.kernel
def hull_force_on_body(index: wp.array(dtype=wp.int32), nb: Neighbourhood, v: wp.array(dtype=wp.vec3),
                       p: wp.array(dtype=float), area: wp.array(dtype=wp.vec3), offset: wp.array(dtype=wp.vec4),
                       arm: wp.array(dtype=wp.vec2), rho: float, viscous: Support,
                       step_values: wp.array(dtype=wp.vec3), slot: int, gravity_slot: int,
                       force: wp.array(dtype=wp.vec3), torque: wp.array(dtype=wp.vec2)):
    """The fluid's force on body particle j = index[k] as the pressure integrated over the hull: the outline's
    pieces next to WALL particle j (scene/bodies.py HullFaces, upright, about the cog) take the pressure P_j + rho
    g . delta (P_j solved in the PPE, carried hydrostatically over the offset delta from the particle to the face):
      pressure: f = R (-P_j S - rho Q R^T g),  moment -P_j M - rho (R^T g) . N     (R: the body's rotation)
    where P_j > 0 (a dry hull particle, P = 0, carries nothing), zero on dummies; plus the viscous reaction as
    fluid_force_on_body's. This is the force the pressure field the fluid feels through its gradient puts on the
    hull, whatever the gradient's form; eq. (5)'s pair sum (fluid_force_on_body) is its reaction only with the
    symmetric gradient. torque[k] = (pressure moment, pressure + viscous moment) about the cog
    (cog x, cog y, angle) = step_values[slot]; g, the frame's gravity at the step's middle = step_values[gravity_slot]."""
    k = wp.tid()
    pose = step_values[slot]
    gravity = step_values[gravity_slot]
    cog = wp.vec3(pose[0], pose[1], 0.0)
    c = wp.cos(pose[2])
    s = wp.sin(pose[2])
    j = index[k]
    gx = c * gravity[0] + s * gravity[1]  # gravity in the body's upright frame, R^T g
    gy = -s * gravity[0] + c * gravity[1]
    fp = wp.vec3(0.0)
    tp = float(0.0)
    pj = p[j]
    if pj > 0.0:
        a = area[k]
        q = offset[k]
        n = arm[k]
        fx = -pj * a[0] - rho * (q[0] * gx + q[1] * gy)
        fy = -pj * a[1] - rho * (q[2] * gx + q[3] * gy)
        fp = wp.vec3(c * fx - s * fy, s * fx + c * fy, 0.0)
        tp = -pj * a[2] - rho * (n[0] * gx + n[1] * gy)
    fv = wp.vec3(0.0)
    x = nb.x
    kind = nb.kind
    xj = x[j]
    if viscous.coefficient > 0.0:
        for m in range(nb.count[j]):
            i = nb.neighbours[m, j]
            if kind[i] != FLUID:
                continue
            fv -= viscous.coefficient * weight(wp.length(xj - x[i]), viscous.re, viscous.weight_kind) * (v[j] - v[i])
    r = xj - cog
    force[k] = fp + fv
    torque[k] = wp.vec2(tp, tp + r[0] * fv[1] - r[1] * fv[0])


@wp.kernel
def hull_dummy_pressure(index: wp.array(dtype=wp.int32), kind: wp.array(dtype=wp.int32),
                        parent: wp.array(dtype=wp.int32), x: wp.array(dtype=wp.vec3), rho: float,
                        step_values: wp.array(dtype=wp.vec3), gravity_slot: int, p: wp.array(dtype=float)):
    """A body's dummy particle j = index[k] takes its hull (WALL) particle's pressure carried hydrostatically,
    P_j = P_parent + rho g . (x_j - x_parent), as the hull's pressure integral carries it to the face
    (hull_force_on_body): the fluid next to the hull then sees the same pressure field, continued linearly into the
    body, that the hull's force is taken from. g: the frame's gravity at the step's middle, step_values[gravity_slot]."""
    k = wp.tid()
    j = index[k]
    if kind[j] == DUMMY:
        w = parent[j]
        p[j] = p[w] + wp.dot(rho * step_values[gravity_slot], x[j] - x[w])
