"""Floating bodies' shapes on the fluid's lattice: particles and mass properties from a [[body]] table.

A body is a polygon filled with particles on the fluid's lattice (upright): its outer walls.wall_layers layers
(one by default) are WALL (in the PPE), the next layers DUMMY (they complete the supports of the hull and of the
fluid next to it), deeper sites are left out. A box whose faces fall between lattice lines (the paper's box: draft
0.05 m = 12.5 spacings of 0.004 m) is moved by half a spacing onto the lattice, since a half-spacing gap to the
water would leave the hull's number density short and its particles flagged as free surface; the whole body
moves, its centre of gravity with it (the body itself is unchanged, only its place in the tank, by at most l0/2
per axis), and the move is reported (`shift`). The body is then turned by its initial angle about its centre of
gravity. Its motion is physics/bodies.py's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.ndimage import distance_transform_cdt
from scipy.spatial import cKDTree

from ..errors import CaseError
from ..kernels.codes import DUMMY, WALL
from .lattice import cells
from .polygons import inside_polygon, polygon_area, polygon_moments, rotate


def body_name(spec, index: int) -> str:
    return spec.name or f"body{index}"


def outline(spec, where: str) -> np.ndarray:
    """The upright body's polygon (n, 2) [m]."""
    if spec.shape == "box":
        if spec.width <= 0 or spec.height <= 0:
            raise CaseError(f"{where}: a box needs width > 0 and height > 0 (m), got width = {spec.width:g}, "
                            f"height = {spec.height:g}")
        cx, cy = spec.center
        w, h = spec.width / 2, spec.height / 2
        return np.array([[cx - w, cy - h], [cx + w, cy - h], [cx + w, cy + h], [cx - w, cy + h]])
    poly = np.asarray(spec.polygon, dtype=float)
    if len(poly) < 3:
        raise CaseError(f"{where}.polygon needs at least 3 vertices [[x, y], ...], got {len(poly)}")
    if abs(polygon_area(poly)) < 1e-12:
        raise CaseError(f"{where}.polygon has zero area")
    return poly


@dataclass
class BodyGeometry:
    """A body's particles on the host, and its mass properties."""

    name: str
    x: np.ndarray  # (n, 2) initial positions (turned by the initial angle)
    kind: np.ndarray  # WALL or DUMMY
    rest: np.ndarray  # (n, 2) position relative to the cog, upright
    polygon: np.ndarray  # upright outline
    cog: np.ndarray  # (2,)
    angle: float  # initial angle [rad]
    mass: float  # kg/m
    inertia: float  # kg m^2/m about the cog
    area: float  # m^2
    spec: object = field(repr=False, default=None)
    shift: np.ndarray = field(default_factory=lambda: np.zeros(2))  # how far the box moved onto the lattice [m]
    faces: "HullFaces | None" = field(repr=False, default=None)  # the hull's outline shared among its WALL particles

    def covered_polygon(self) -> np.ndarray:
        """The outline at the initial angle."""
        return self.cog + rotate(self.polygon - self.cog, self.angle)


@dataclass
class HullFaces:
    """The body's outline shared among its WALL particles, for the hull's pressure integral (kernels/body.py
    `hull_force_on_body`), upright and relative to the cog: the outline is sampled (`SAMPLES_PER_SPACING` points a
    spacing) and each piece given to the nearest WALL particle j, which then carries, over its pieces of length ds,
    outward normal n, arm r (from the cog) and offset delta = r - rest_j from the particle,
      area[j] = (sum n ds, sum (r x n) ds)                               (vector area, its moment)
      offset[j] = sum n delta^T ds (row-major 2 x 2), arm[j] = sum delta (r x n) ds.
    With the pressure at a piece taken as P_j + rho g . delta (the particle's pressure carried hydrostatically over
    the half spacing to the face), the force on the upright body is -P_j sum n ds - rho (sum n delta^T ds) g and its
    moment -P_j sum (r x n) ds - rho g . sum delta (r x n) ds (g in the body's frame). Zero for dummies."""

    area: np.ndarray  # (n, 3): S_x, S_y, M
    offset: np.ndarray  # (n, 4): Q_xx, Q_xy, Q_yx, Q_yy
    arm: np.ndarray  # (n, 2)


SAMPLES_PER_SPACING = 16


def hull_faces(rest: np.ndarray, kind: np.ndarray, polygon: np.ndarray, cog: np.ndarray, l0: float) -> HullFaces:
    """HullFaces of a body: rest (n, 2) positions relative to the cog, upright; polygon: the upright outline [m]."""
    poly = np.asarray(polygon, dtype=float) - np.asarray(cog, dtype=float)
    twice_area = float(np.sum(poly[:, 0] * np.roll(poly[:, 1], -1) - np.roll(poly[:, 0], -1) * poly[:, 1]))
    sign = 1.0 if twice_area > 0 else -1.0  # anticlockwise: the outward normal of an edge e is (e_y, -e_x)
    walls = np.flatnonzero(kind == WALL)
    tree = cKDTree(rest[walls])
    n = len(rest)
    area, offset, arm = np.zeros((n, 3)), np.zeros((n, 2, 2)), np.zeros((n, 2))
    for k in range(len(poly)):
        a, b = poly[k], poly[(k + 1) % len(poly)]
        edge = b - a
        length = float(np.hypot(*edge))
        if length == 0.0:
            continue
        m = max(1, int(math.ceil(length / l0 * SAMPLES_PER_SPACING)))
        points = a + ((np.arange(m) + 0.5) / m)[:, None] * edge
        ds = length / m
        normal = sign * np.array([edge[1], -edge[0]]) / length
        owner = walls[tree.query(points)[1]]
        delta = points - rest[owner]
        moment = (points[:, 0] * normal[1] - points[:, 1] * normal[0]) * ds
        np.add.at(area, owner, np.concatenate([np.tile(normal * ds, (m, 1)), moment[:, None]], axis=1))
        np.add.at(offset, owner, normal[None, :, None] * delta[:, None, :] * ds)
        np.add.at(arm, owner, delta * moment[:, None])
    return HullFaces(area, offset.reshape(n, 4), arm)


def build_body(spec, index: int, l0: float, dummy_layers: int, fluid_density: float, from_lattice,
               wall_layers: int = 1) -> BodyGeometry:
    """The particles and mass properties of [[body]] number `index`. from_lattice(x0, x1, y0, y1) gives the
    lattice site centres (X, Y) covering a box, so that an upright body lies on the fluid's lattice."""
    where = f"body[{index}]"
    poly = outline(spec, where)
    area, centroid, polar = polygon_moments(poly)
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    shift = np.zeros(2)
    if spec.shape == "box":  # on the fluid's lattice: a face between two lattice lines moves down/left by l0/2
        nx, ny = cells(spec.width, l0, f"{where}.width"), cells(spec.height, l0, f"{where}.height")
        first = np.floor(lo / l0 + 1e-9).astype(int)  # lattice cell of the first column and row
        shift = first * l0 - lo
        shift[np.abs(shift) < 1e-9 * l0] = 0.0
        I, J = np.meshgrid(np.arange(-1, nx + 1), np.arange(-1, ny + 1), indexing="ij")
        X, Y = (first[0] + I + 0.5) * l0, (first[1] + J + 0.5) * l0
        poly = poly + shift
        area, centroid, polar = polygon_moments(poly)
    else:
        X, Y = from_lattice(lo[0] - l0, hi[0] + l0, lo[1] - l0, hi[1] + l0)

    inside = inside_polygon(X, Y, poly)
    if inside.sum() < 4:
        raise CaseError(f"{where} holds fewer than 4 lattice sites at particles.spacing = {l0:g} m: make it larger "
                        f"or the spacing finer")
    layer = distance_transform_cdt(inside, metric="chessboard")
    keep = inside & (layer <= wall_layers + dummy_layers)
    kind = np.where(layer[keep] <= wall_layers, WALL, DUMMY).astype(np.int32)
    pts = np.stack([X[keep], Y[keep]], axis=1)
    if spec.mass > 0:
        mass = spec.mass
    elif spec.density > 0:
        mass = spec.density * area
    else:
        raise CaseError(f"{where}: give mass (kg/m) or density (kg/m^3), both are 0")
    if spec.mass > 0 and spec.density > 0 and abs(spec.density * area - spec.mass) > 1e-6 * spec.mass:
        raise CaseError(f"{where}: mass = {spec.mass:g} kg/m and density x area = {spec.density * area:g} kg/m "
                        f"disagree; give one of them")
    cog = centroid if spec.cog is None else np.asarray(spec.cog, dtype=float) + shift  # moves with the body
    # a uniform body of this mass: polar moment about the centroid, moved to the cog (parallel axes)
    inertia = spec.inertia if spec.inertia > 0 else mass * (polar / area + float(np.sum((cog - centroid) ** 2)))
    angle = math.radians(spec.angle)
    rest = pts - cog
    x = cog + rotate(rest, angle)
    ratio = mass / (fluid_density * area)
    if not 0.0 < ratio < 100:
        raise CaseError(f"{where}: mass / (fluid density x area) = {ratio:.3g} is out of range (0, 100)")
    faces = hull_faces(rest, kind, poly, cog, l0)
    return BodyGeometry(body_name(spec, index), x, kind, rest, poly, cog, angle, float(mass), float(inertia),
                        area, spec, shift, faces)
