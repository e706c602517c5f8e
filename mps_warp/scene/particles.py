"""Particle geometry on the lattice of spacing l0: water, walls, dummies, and the groups that move.

Lattice sites are cell centres, x = (i + 1/2) l0 with the tank's inner corner at (0, 0), so the tank's inner
faces and a fluid block's edges lie half a spacing outside the outermost particles. The geometry is a mask
of solid sites: the tank (everything outside its inner rectangle), the beach and any other solid. The
chessboard distance of a solid site to the nearest open site is its layer: layers 1 to walls.wall_layers (1 by
default) are WALL (in the PPE), the next dummy_layers are DUMMY (fill the supports; their pressure comes from the
nearest wall particle, `parent`, walls.dummy_pressure), deeper sites are not needed and left out. Water is every
site of a [[fluid]] block that is not solid, so a block may run into the beach.

Solid sites belong to a motion group: 0 is fixed, 1 is the piston wavemaker (the tank's left wall above the
bottom) when the case has one. A moving group is a rigid body whose particles follow a prescribed motion.
Floating bodies ([[body]], scene/bodies.py) come last, body k in group FIRST_BODY + k.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.ndimage import distance_transform_cdt
from scipy.spatial import cKDTree

from ..errors import CaseError
from ..kernels.codes import DUMMY, FLUID, KIND_NAMES, WALL
from .bodies import build_body, outline
from .lattice import aligned, cells
from .polygons import distance_to_outline, inside_polygon

FIXED, PISTON, FIRST_BODY = 0, 1, 2  # motion groups
MAX_SITES = 50_000_000  # lattice sites (about 6 GB of host arrays while building)


@dataclass
class Particles:
    """Initial particles on the host: positions (N, 3) with z = 0 in 2D, kind codes, dummy parents, groups."""

    x: np.ndarray
    kind: np.ndarray
    parent: np.ndarray
    group: np.ndarray  # motion group of each particle (0 fixed; fluid 0 too)
    lower: np.ndarray  # corner of the domain, (3,)
    upper: np.ndarray
    bodies: list = field(default_factory=list)  # BodyGeometry of each [[body]]
    body_index: list = field(default_factory=list)  # particle indices of each body

    @property
    def count(self) -> int:
        return len(self.kind)

    def counts(self) -> dict[str, int]:
        return {name: int((self.kind == code).sum()) for code, name in KIND_NAMES.items()}


def dummy_layers(case) -> int:
    """`walls.dummy_layers`, or enough to complete every support of the deepest wall layer: ceil(max re) - 1."""
    mps = case.mps
    return case.walls.dummy_layers or int(math.ceil(max(mps.re_density, mps.re_laplacian, mps.re_gradient) - 1e-9)) - 1


def solid_layers(case) -> int:
    """Wall and dummy layers together."""
    return case.walls.wall_layers + dummy_layers(case)


def beach_polygon(case) -> np.ndarray | None:
    """The beach as a polygon (x, y) [m]: a plane slope rising from the toe to the right wall."""
    b = case.beach
    if not b.enabled:
        return None
    w, h = case.tank.width, case.tank.height
    if not 0 <= b.toe < w:
        raise CaseError(f"beach.toe = {b.toe:g} m must lie inside the tank, [0, {w:g}) m")
    top = min(h, b.slope * (w - b.toe))
    return np.array([[b.toe, 0.0], [b.toe + top / b.slope, top], [w, top], [w, 0.0]])


def build_particles(case) -> Particles:
    """All particles of a case, fluid first, then walls and dummies; raises CaseError if the geometry does not fit."""
    l0 = case.spacing
    tank = case.tank
    layers = solid_layers(case)
    nx = cells(tank.width, l0, "tank.width")
    ny = cells(tank.height, l0, "tank.height")
    sites = (nx + 2 * layers) * (ny + 2 * layers)
    if sites > MAX_SITES:
        raise CaseError(f"particles.spacing = {l0:g} m makes a lattice of {sites:,} sites for the "
                        f"{tank.width:g} m x {tank.height:g} m tank, more than the {MAX_SITES:,} this build allows; "
                        f"use a coarser spacing")
    # The lattice: the tank's inner cells plus `layers` of wall all around, plus open air above an open tank.
    i = np.arange(-layers, nx + layers)
    j = np.arange(-layers, ny + layers)
    I, J = np.meshgrid(i, j, indexing="ij")
    X, Y = (I + 0.5) * l0, (J + 0.5) * l0
    inner = (I >= 0) & (I < nx) & (J >= 0) & (J < ny)
    solid = ~inner if tank.closed_top else ~inner & (J < ny)  # an open tank's walls end at its height
    group = np.zeros(I.shape, dtype=np.int32)
    polygon = beach_polygon(case)
    if polygon is not None:
        solid |= inner & inside_polygon(X, Y, polygon)
    if case.wavemaker.kind != "none":
        paddle = solid & (I < 0) & (J >= 0)  # the left wall above the bottom
        if tank.closed_top:
            paddle &= J < ny
        group[paddle] = PISTON
    layer = distance_transform_cdt(solid, metric="chessboard")
    # Water: the fluid blocks' sites, minus any solid.
    water = np.zeros(I.shape, dtype=bool)
    for index, block in enumerate(case.fluid):
        where = f"fluid[{index}]"
        x, y = block.x, block.y
        if x[0] < -1e-12 or x[1] > tank.width + 1e-12 or y[0] < -1e-12 or y[1] > tank.height + 1e-12:
            raise CaseError(f"{where} = x {x}, y {y} does not fit in the tank [0, {tank.width:g}] x "
                            f"[0, {tank.height:g}] m")
        i0, i1 = aligned(x[0], l0, f"{where}.x[0]"), aligned(x[1], l0, f"{where}.x[1]")
        j0, j1 = aligned(y[0], l0, f"{where}.y[0]"), aligned(y[1], l0, f"{where}.y[1]")
        block_sites = (I >= i0) & (I < i1) & (J >= j0) & (J < j1)
        if (water & block_sites).any():
            raise CaseError(f"{where} overlaps an earlier [[fluid]] block; give blocks that do not share area")
        water |= block_sites
    water &= ~solid
    bodies = _build_bodies(case, X, Y, solid, water)
    if not water.any():
        raise CaseError("the [[fluid]] blocks hold no water particle (they lie inside solids)")
    wall = solid & (layer <= case.walls.wall_layers)
    dummy = solid & (layer > case.walls.wall_layers) & (layer <= layers)
    order = [water, wall, dummy]
    x = np.concatenate([np.stack([X[m], Y[m], np.zeros(m.sum())], axis=1) for m in order])
    kind = np.concatenate([np.full(m.sum(), k, dtype=np.int32) for k, m in zip((FLUID, WALL, DUMMY), order)])
    grp = np.concatenate([group[m] for m in order]).astype(np.int32)
    body_index = []
    for k, b in enumerate(bodies):
        body_index.append(np.arange(len(kind), len(kind) + len(b.kind)))
        x = np.concatenate([x, np.stack([b.x[:, 0], b.x[:, 1], np.zeros(len(b.kind))], axis=1)])
        kind = np.concatenate([kind, b.kind])
        grp = np.concatenate([grp, np.full(len(b.kind), FIRST_BODY + k, dtype=np.int32)])
    parent = np.arange(len(kind), dtype=np.int32)
    for g in np.unique(grp):
        walls_g = np.flatnonzero((kind == WALL) & (grp == g))
        dummies_g = np.flatnonzero((kind == DUMMY) & (grp == g))
        if len(dummies_g) and len(walls_g):
            _, nearest = cKDTree(x[walls_g, :2]).query(x[dummies_g, :2])
            parent[dummies_g] = walls_g[nearest]
    pad = (layers + 2) * l0 + stroke_margin(case)
    lower = np.array([-pad, -layers * l0 - 2 * l0, -l0])
    # An open tank's domain reaches 4 tank heights up: spray may fly above the walls (a droplet at 2 heights
    # stopped the a/40 dam break and the inviscid one, docs/extreme.md), while a blow-up still leaves it fast.
    top = tank.height + layers * l0 + 2 * l0 if tank.closed_top else 4.0 * tank.height + pad
    upper = np.array([tank.width + layers * l0 + 2 * l0, top, l0])
    return Particles(x=x, kind=kind, parent=parent, group=grp, lower=lower, upper=upper, bodies=bodies,
                     body_index=body_index)


def _build_bodies(case, X, Y, solid, water) -> list:
    """The [[body]] particles; removes from `water` the sites a body covers or comes closer to than l0/2."""
    l0 = case.spacing
    tank = case.tank

    def from_lattice(x0, x1, y0, y1):
        i = np.arange(math.floor(x0 / l0), math.ceil(x1 / l0) + 1)
        j = np.arange(math.floor(y0 / l0), math.ceil(y1 / l0) + 1)
        I, J = np.meshgrid(i, j, indexing="ij")
        return (I + 0.5) * l0, (J + 0.5) * l0

    bodies = []
    solid_points = np.stack([X[solid], Y[solid]], axis=1)
    tree = cKDTree(solid_points) if len(solid_points) else None
    diagonal = math.hypot(tank.width, tank.height)
    for k, spec in enumerate(case.body):
        size = np.ptp(outline(spec, f"body[{k}]"), axis=0)
        if size.max() > diagonal:  # before its particles are laid out: a body this big cannot fit at any angle
            raise CaseError(f"body[{k}] is {size[0]:.4g} m x {size[1]:.4g} m: it cannot fit in the tank, "
                            f"{tank.width:g} m x {tank.height:g} m (diagonal {diagonal:.4g} m)")
        b = build_body(spec, k, l0, dummy_layers(case), case.physics.density, from_lattice,
                       case.walls.wall_layers)
        where = f"body[{k}] ({b.name})"
        lo, hi = b.x.min(axis=0), b.x.max(axis=0)
        if lo[0] < 0 or hi[0] > tank.width or lo[1] < 0 or hi[1] > tank.height:
            raise CaseError(f"{where} reaches [{lo[0]:.4g}, {hi[0]:.4g}] x [{lo[1]:.4g}, {hi[1]:.4g}] m, outside the "
                            f"tank [0, {tank.width:g}] x [0, {tank.height:g}] m")
        if tree is not None and tree.query(b.x)[0].min() < 0.75 * l0:
            raise CaseError(f"{where} overlaps or touches a wall or the beach; keep it at least a spacing clear")
        for other in bodies:
            if cKDTree(other.x).query(b.x)[0].min() < 0.75 * l0:
                raise CaseError(f"{where} overlaps body {other.name}")
        covered = b.covered_polygon()
        candidates = water & (distance_to_outline(X, Y, covered) < 2 * l0)
        near = np.zeros_like(water)
        near[candidates] = cKDTree(b.x).query(np.stack([X[candidates], Y[candidates]], axis=1))[0] < 0.75 * l0
        water &= ~(near | inside_polygon(X, Y, covered))
        bodies.append(b)
    return bodies


def stroke_margin(case) -> float:
    """How far a moving wall may travel beyond its rest position [m] (for the domain bounds)."""
    if case.wavemaker.kind == "none":
        return 0.0
    return 2.0 * case.tank.width  # generous: a paddle series may move far; the bound only catches escapes


def fluid_height(particles: Particles, spacing: float) -> float:
    """Height of the fluid from the lowest to the highest particle, plus one spacing (its thickness)."""
    y = particles.x[particles.kind == FLUID, 1]
    return float(y.max() - y.min() + spacing)
