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
