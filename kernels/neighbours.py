"""Neighbour list from the hash grid, and the number density, eq. (6)."""

import warp as wp

from .weight import weight

wp.set_module_options({"enable_backward": False})


@wp.kernel
def build_neighbour_list(
    grid: wp.uint64,
    x: wp.array(dtype=wp.vec3),
    radius: float,
    neighbours: wp.array2d(dtype=wp.int32),
    count: wp.array(dtype=wp.int32),
    most: wp.array(dtype=wp.int32),
):
    """Lists every j != i with |x_j - x_i| < radius; stores and counts up to neighbours.shape[0] (so a reader
    never leaves the storage). `most` is the largest true count of the particles over the capacity (build again
    with room for it), 0 when all fit: only those particles touch it, so the normal build has no atomic (one
    contended atomic per particle before 2026-12-16)."""
    tid = wp.tid()
    i = wp.hash_grid_point_id(grid, tid)
    xi = x[i]
    capacity = neighbours.shape[0]
    n = int(0)
    for j in wp.hash_grid_query(grid, xi, radius):
        if j != i:
            if wp.length(x[j] - xi) < radius:
                if n < capacity:
                    neighbours[n, i] = j
                n += 1
    count[i] = wp.min(n, capacity)
    if n > capacity:
        wp.atomic_max(most, 0, n)


@wp.func
def moved(i: int, x: wp.array(dtype=wp.vec3), built_at: wp.array(dtype=wp.vec3)) -> float:
    """How far particle i is from where it was when the list was built (the same value in every check)."""
    return wp.length(x[i] - built_at[i])


@wp.kernel
def list_is_stale(
    x: wp.array(dtype=wp.vec3),
    v: wp.array(dtype=wp.vec3),
    built_at: wp.array(dtype=wp.vec3),
    dt: float,
    acceleration: float,
    half_skin: float,
    stale: wp.array(dtype=wp.int32),
):
    """stale[0] = 1 if a particle has moved, since the list was built, so far that with this step's reach it could
    come within the kernel radius of a particle the list left out: |x - built_at| + (|v| + a dt) dt >= half the
    skin (two particles close in on each other by at most the sum of their moves). Never clears the flag."""
    i = wp.tid()
    if moved(i, x, built_at) + (wp.length(v[i]) + acceleration * dt) * dt >= half_skin:
        stale[0] = 1


@wp.kernel
def moved_max(x: wp.array(dtype=wp.vec3), built_at: wp.array(dtype=wp.vec3), half_skin: float, slot: int,
              largest: wp.array(dtype=float)):
    """largest[slot] = the largest move since the list was built among particles that moved half the skin or more
    (only those touch it: two particles can close in by the skin only if one of them moved half of it)."""
    i = wp.tid()
    d = moved(i, x, built_at)
    if d >= half_skin:
        wp.atomic_max(largest, slot, d)


@wp.kernel
def moved_pairs(x: wp.array(dtype=wp.vec3), built_at: wp.array(dtype=wp.vec3), skin: float, slot: int,
                largest: wp.array(dtype=float), hits: wp.array(dtype=wp.int32)):
    """hits[slot] = how many particles moved at least (skin - the largest move): two or more means the two largest
    moves add up to the skin, so a pair the list left out may have closed in to within the kernel radius."""
    i = wp.tid()
    if moved(i, x, built_at) >= skin - largest[slot]:
        wp.atomic_add(hits, slot, 1)


@wp.kernel
def count_build(builds: wp.array(dtype=wp.int32), stale: wp.array(dtype=wp.int32)):
    builds[0] = builds[0] + 1
    stale[0] = 0


@wp.kernel
def number_density(
    x: wp.array(dtype=wp.vec3),
    neighbours: wp.array2d(dtype=wp.int32),
    count: wp.array(dtype=wp.int32),
    re: float,
    weight_kind: int,
    n_out: wp.array(dtype=float),
):
    """Eq. (6): n_i = sum_{j != i} W(|r_ij|), over particles of every kind."""
    i = wp.tid()
    xi = x[i]
    n = float(0.0)
    for m in range(count[i]):
        j = neighbours[m, i]
        n += weight(wp.length(x[j] - xi), re, weight_kind)
    n_out[i] = n
