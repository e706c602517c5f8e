"""Neighbour list from a sorted cell list, its staleness checks, and the number density, eq. (6).

The cell list numbers cells as `wp.HashGrid` does (cell (cx, cy) of a position is floor(x / width) per axis) and
a query visits them in its order (x fastest, then y), the particles of a cell in ascending index (a stable sort),
so the list holds every neighbour in the order a hash-grid query gives. Unlike `wp.HashGrid`, whose build copies its
descriptor from one host-side variable shared by every grid, it is plain device arrays: several lists may be built
in captured CUDA graphs side by side."""

import warp as wp

from .codes import FLUID, step_dt
from .options import MODULE_OPTIONS
from .weight import Support, weight, wendland

wp.set_module_options(MODULE_OPTIONS)


@wp.struct
class Neighbourhood:
    """The neighbour list's view of the particles: positions and kinds, and neighbours[m, i] (the m-th neighbour of
    particle i, m < count[i]). The operators read every neighbour through it."""

    x: wp.array(dtype=wp.vec3)
    kind: wp.array(dtype=wp.int32)
    neighbours: wp.array2d(dtype=wp.int32)
    count: wp.array(dtype=wp.int32)


@wp.struct
class CellList:
    """Cells of side 1 / inv [m]: world cell (cx, cy) = (floor(x inv), floor(y inv)) is stored at
    (cy - y0) nx + (cx - x0), clamped into the nx x ny grid. After a build, order[k] is the particle in slot k when
    sorted by cell, and a cell's particles are slots start[c] .. end[c] - 1."""

    inv: float
    x0: int
    y0: int
    nx: int
    ny: int
    order: wp.array(dtype=wp.int32)
    start: wp.array(dtype=wp.int32)
    end: wp.array(dtype=wp.int32)


@wp.func
def world_cell(v: float) -> int:
    return int(wp.floor(v))


@wp.func
def stored_cell(cells: CellList, cx: int, cy: int) -> int:
    return wp.clamp(cy - cells.y0, 0, cells.ny - 1) * cells.nx + wp.clamp(cx - cells.x0, 0, cells.nx - 1)


@wp.kernel
def cell_keys(x: wp.array(dtype=wp.vec3), cells: CellList, keys: wp.array(dtype=wp.int32),
              values: wp.array(dtype=wp.int32)):
    """The sort's keys (each particle's stored cell) and values (its index)."""
    i = wp.tid()
    xi = x[i]
    keys[i] = stored_cell(cells, world_cell(xi[0] * cells.inv), world_cell(xi[1] * cells.inv))
    values[i] = i


@wp.kernel
def cell_ranges(keys: wp.array(dtype=wp.int32), n: int, start: wp.array(dtype=wp.int32),
                end: wp.array(dtype=wp.int32)):
    """start[c], end[c] of every cell from the sorted keys (cells without particles keep 0, 0)."""
    k = wp.tid()
    c = keys[k]
    if k == 0:
        start[c] = k
    elif keys[k - 1] != c:
        start[c] = k
    if k == n - 1:
        end[c] = k + 1
    elif keys[k + 1] != c:
        end[c] = k + 1


def _neighbour_list_kernel(branch_free: bool):
    """The list's build; branch_free (the CPU's variant, where one thread walks its candidates in turn and the
    unpredictable distance test's branch cost more than the store): every candidate is stored at slot
    min(n, capacity) and n counts those within the radius, so each slot below the count ends up holding the same
    neighbour as the plain variant's conditional store (the spare slot `capacity` takes the rest)."""

    def build_neighbour_list(
        cells: CellList,
        x: wp.array(dtype=wp.vec3),
        radius: float,
        neighbours: wp.array2d(dtype=wp.int32),
        count: wp.array(dtype=wp.int32),
        most: wp.array(dtype=wp.int32),
    ):
        """Lists every j != i with |x_j - x_i| < radius; stores and counts up to capacity = neighbours.shape[0] - 1
        (the last slot is spare: a reader never leaves the storage). `most` is the largest true count of the
        particles over the capacity (build again with room for it), 0 when all fit: only those particles touch it,
        so the normal build has no contended atomic. Thread k takes particle order[k] (cell-ordered threads read
        nearby memory)."""
        tid = wp.tid()
        i = cells.order[tid]
        xi = x[i]
        capacity = neighbours.shape[0] - 1
        radius2 = radius * radius
        n = int(0)
        x_start = world_cell((xi[0] - radius) * cells.inv)
        x_end = world_cell((xi[0] + radius) * cells.inv)
        y_start = world_cell((xi[1] - radius) * cells.inv)
        y_end = world_cell((xi[1] + radius) * cells.inv)
        y_start = wp.max(y_start, cells.y0)
        y_end = wp.min(y_end, cells.y0 + cells.ny - 1)
        x_start = wp.max(x_start, cells.x0)
        x_end = wp.min(x_end, cells.x0 + cells.nx - 1)
        for cy in range(y_start, y_end + 1):
            for cx in range(x_start, x_end + 1):  # cells off the grid hold no particle inside the domain
                c = stored_cell(cells, cx, cy)
                for k in range(cells.start[c], cells.end[c]):
                    j = cells.order[k]
                    if wp.static(branch_free):
                        neighbours[wp.min(n, capacity), i] = j
                        n += int(j != i) * int(wp.length_sq(x[j] - xi) < radius2)
                    else:
                        if j != i:
                            if wp.length_sq(x[j] - xi) < radius2:
                                if n < capacity:
                                    neighbours[n, i] = j
                                n += 1
        count[i] = wp.min(n, capacity)
        if n > capacity:
            wp.atomic_max(most, 0, n)

    name = "build_neighbour_list_branch_free" if branch_free else "build_neighbour_list"
    build_neighbour_list.__name__ = build_neighbour_list.__qualname__ = name
    return wp.kernel(build_neighbour_list)


build_neighbour_list = _neighbour_list_kernel(False)
build_neighbour_list_branch_free = _neighbour_list_kernel(True)


@wp.func
def moved(i: int, x: wp.array(dtype=wp.vec3), built_at: wp.array(dtype=wp.vec3)) -> float:
    """How far particle i is from where it was when the list was built (the same value in every check)."""
    return wp.length(x[i] - built_at[i])


@wp.kernel
def list_is_stale(
    x: wp.array(dtype=wp.vec3),
    v: wp.array(dtype=wp.vec3),
    built_at: wp.array(dtype=wp.vec3),
    clock: wp.array(dtype=wp.vec3),
    slot: int,
    acceleration: float,
    half_skin: float,
    stale: wp.array(dtype=wp.int32),
):
    """stale[0] = 1 if a particle has moved, since the list was built, so far that with this step's reach it could
    come within the kernel radius of a particle the list left out: |x - built_at| + (|v| + a dt) dt >= half the
    skin (two particles close in on each other by at most the sum of their moves). Never clears the flag."""
    i = wp.tid()
    dt = step_dt(clock, slot)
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
def number_density(nb: Neighbourhood, support: Support, n_out: wp.array(dtype=float)):
    """Eq. (6): n_i = sum_{j != i} W(|r_ij|), over particles of every kind (support.coefficient unused)."""
    i = wp.tid()
    x = nb.x
    xi = x[i]
    n = float(0.0)
    for m in range(nb.count[i]):
        j = nb.neighbours[m, i]
        n += weight(wp.length(x[j] - xi), support.re, support.weight_kind)
    n_out[i] = n


@wp.kernel
def number_density_and_term(nb: Neighbourhood, support: Support, term_re: float, n_out: wp.array(dtype=float),
                            term_out: wp.array(dtype=float)):
    """Eq. (6)'s n_i as `number_density` (the same sum, bit for bit) and, in the same loop, the PPE density term's
    number density: sum_j wendland(|r_ij|, term_re) over particles of every kind (term_re <= the list's radius)."""
    i = wp.tid()
    x = nb.x
    xi = x[i]
    n = float(0.0)
    t = float(0.0)
    for m in range(nb.count[i]):
        j = nb.neighbours[m, i]
        d = wp.length(x[j] - xi)
        n += weight(d, support.re, support.weight_kind)
        t += wendland(d, term_re)
    n_out[i] = n
    term_out[i] = t


@wp.kernel
def density_term_under_surface(nb: Neighbourhood, surface: wp.array(dtype=wp.int32), reach: float, boost: float,
                               term: wp.array(dtype=float)):
    """In place: the density term's number density of a particle within `reach` of a fluid particle flagged as free
    surface (and not one itself) times `boost`, the full lattice's sum over that of the row under a flat surface, so
    that the row under the surface is compared with what the lattice gives it there (ppe.density_surface_row)."""
    i = wp.tid()
    if surface[i] == 1:
        return
    x = nb.x
    xi = x[i]
    near = int(0)
    for m in range(nb.count[i]):
        j = nb.neighbours[m, i]
        if surface[j] == 1 and nb.kind[j] == FLUID:
            if wp.length(x[j] - xi) < reach:
                near = 1
    if near == 1:
        term[i] = term[i] * boost

