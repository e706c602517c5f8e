"""Time integration: the predictor (step a), the pressure corrector (step c), pairwise collision."""

import warp as wp

from .codes import DUMMY, FLUID, step_dt
from .neighbours import Neighbourhood
from .options import MODULE_OPTIONS

wp.set_module_options(MODULE_OPTIONS)


@wp.kernel
def predict(
    kind: wp.array(dtype=wp.int32),
    acc: wp.array(dtype=wp.vec3),
    clock: wp.array(dtype=wp.vec3),
    slot: int,
    x: wp.array(dtype=wp.vec3),
    v: wp.array(dtype=wp.vec3),
):
    """Step (a): v* = v + dt (g + a_visc), x* = x + dt v*, fluid only; dt and g from the clock's slots (codes.step_dt)."""
    i = wp.tid()
    if kind[i] != FLUID:
        return
    dt = step_dt(clock, slot)
    gravity = clock[slot + 1]
    vi = v[i] + dt * (gravity + acc[i])
    v[i] = vi
    x[i] = x[i] + dt * vi


@wp.kernel
def correct(
    kind: wp.array(dtype=wp.int32),
    grad: wp.array(dtype=wp.vec3),
    rho: float,
    clock: wp.array(dtype=wp.vec3),
    slot: int,
    x: wp.array(dtype=wp.vec3),
    v: wp.array(dtype=wp.vec3),
):
    """Step (c): v' = -dt/rho grad P; v += v', x += dt v', fluid only."""
    i = wp.tid()
    if kind[i] != FLUID:
        return
    dt = step_dt(clock, slot)
    dv = -dt / rho * grad[i]
    v[i] = v[i] + dv
    x[i] = x[i] + dt * dv


@wp.kernel
def collision_impulse(nb: Neighbourhood, v: wp.array(dtype=wp.vec3), distance: float, restitution: float,
                      dv: wp.array(dtype=wp.vec3)):
    """Pairwise collision (Koshizuka et al.): for fluid i and any j closer than `distance` and approaching, the
    normal relative velocity is reversed with the restitution coefficient. Equal masses for fluid-fluid pairs,
    walls and dummies infinitely heavy. Each particle gathers its own change (deterministic)."""
    i = wp.tid()
    dv[i] = wp.vec3(0.0)
    kind = nb.kind
    if kind[i] != FLUID:
        return
    x = nb.x
    xi = x[i]
    vi = v[i]
    s = wp.vec3(0.0)
    for m in range(nb.count[i]):
        j = nb.neighbours[m, i]
        r = x[j] - xi
        d = wp.length(r)
        if d < distance and d > 0.0:
            e = r / d
            approach = wp.dot(vi - v[j], e)
            if approach > 0.0:
                share = 0.5
                if kind[j] != FLUID:
                    share = 1.0
                s -= share * (1.0 + restitution) * approach * e
    dv[i] = s


@wp.kernel
def apply_collision(
    kind: wp.array(dtype=wp.int32), dv: wp.array(dtype=wp.vec3), clock: wp.array(dtype=wp.vec3), slot: int,
    x: wp.array(dtype=wp.vec3), v: wp.array(dtype=wp.vec3)
):
    """v += dv, x += dt dv for fluid particles."""
    i = wp.tid()
    if kind[i] != FLUID:
        return
    dt = step_dt(clock, slot)
    v[i] = v[i] + dv[i]
    x[i] = x[i] + dt * dv[i]


@wp.kernel
def health(
    x: wp.array(dtype=wp.vec3),
    v: wp.array(dtype=wp.vec3),
    kind: wp.array(dtype=wp.int32),
    surface: wp.array(dtype=wp.int32),
    lower: wp.vec3,
    upper: wp.vec3,
    threads: int,
    max_speed2: wp.array(dtype=float),
    counts: wp.array(dtype=wp.int32),
):
    """Cheap per-step check: the largest fluid |v|^2; counts[0]: particles non-finite or outside the domain;
    counts[1]: fluid particles on the free surface. Thread t takes particles t, t + T, ... (T = `threads`) and
    adds its own maximum and counts atomically: T atomics, not one per particle (a contended float atomic per particle
    is slow on a GPU: bench/NOTES.md). Max and integer sums do not depend on the order."""
    t = wp.tid()
    s2_max = float(0.0)
    bad = int(0)
    at_surface = int(0)
    for i in range(t, x.shape[0], threads):
        if kind[i] != DUMMY:
            xi = x[i]
            vi = v[i]
            s2 = wp.dot(vi, vi)
            finite = wp.isfinite(s2) and wp.isfinite(xi[0]) and wp.isfinite(xi[1]) and wp.isfinite(xi[2])
            inside = xi[0] >= lower[0] and xi[0] <= upper[0] and xi[1] >= lower[1] and xi[1] <= upper[1]
            inside = inside and xi[2] >= lower[2] and xi[2] <= upper[2]
            if not (finite and inside):
                bad += 1
            elif kind[i] == FLUID:
                s2_max = wp.max(s2_max, s2)
                if surface[i] == 1:
                    at_surface += 1
    if bad > 0:
        wp.atomic_add(counts, 0, bad)
    if at_surface > 0:
        wp.atomic_add(counts, 1, at_surface)
    wp.atomic_max(max_speed2, 0, s2_max)
