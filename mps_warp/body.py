"""Rigid floating bodies: geometry and mass properties from the case, the rigid motion, the fluid's force.

A body is a polygon filled with particles on the fluid's lattice (upright): its outer walls.wall_layers layers
(one by default) are WALL (in the PPE), the next layers DUMMY (they complete the supports of the hull and of the
fluid next to it), deeper sites are left out. A box whose faces fall between lattice lines (the paper's box: draft
0.05 m = 12.5 spacings of 0.004 m) is moved by half a spacing onto the lattice, since a half-spacing gap to the
water would leave the hull's number density short and its particles flagged as free surface; the whole body
moves, its centre of gravity with it (the body itself is unchanged, only its place in the tank, by at most l0/2
per axis), and the move is reported (`shift`). The body is then turned by its initial angle about its centre of
gravity; fluid sites inside it, or closer than 0.75 spacings to one of its particles, are removed.

Motion (per degree of freedom q = surge x, heave y, roll theta of the centre of gravity): leapfrog, second
order for a fixed step. The step from t to t + dt first drifts q(t + dt) = q(t) + dt u, with u the velocity at
t + dt/2, and places the body's particles there, moving at u (their velocity enters the PPE source). After the
pressure solve the fluid force Q(t + dt) on the body (pressure and viscous reaction, kernels/body.py) kicks
u += dt Q / m for the free degrees of freedom (m: mass, or roll inertia; gravity adds M g to surge and heave).
The first step starts from u = the initial velocity (zero), without the half kick of the initial force.
A fixed degree of freedom keeps its initial value; a prescribed one follows q0 + A sin(2 pi t / period).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import warp as wp
from scipy.ndimage import distance_transform_cdt

from .errors import CaseError
from .kernels import body as bk

DOFS = ("surge", "heave", "roll")
WALL_KIND, DUMMY_KIND = 1, 2  # geometry.WALL, geometry.DUMMY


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


def polygon_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def polygon_moments(poly: np.ndarray) -> tuple[float, np.ndarray, float]:
    """Area, centroid and polar second moment of area about the centroid, of a simple polygon."""
    x, y = poly[:, 0], poly[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cross = x * y1 - x1 * y
    area = 0.5 * cross.sum()
    cx = ((x + x1) * cross).sum() / (6 * area)
    cy = ((y + y1) * cross).sum() / (6 * area)
    ixx = ((y * y + y * y1 + y1 * y1) * cross).sum() / 12  # about the origin
    iyy = ((x * x + x * x1 + x1 * x1) * cross).sum() / 12
    polar = ixx + iyy - area * (cx * cx + cy * cy)
    if area < 0:
        area, polar = -area, -polar
    return float(area), np.array([cx, cy]), float(polar)


def rotate(points: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.stack([c * points[:, 0] - s * points[:, 1], s * points[:, 0] + c * points[:, 1]], axis=1)


def distance_to_outline(px: np.ndarray, py: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance of points to the polygon's edges."""
    d = np.full(px.shape, np.inf)
    for k in range(len(poly)):
        a, b = poly[k], poly[(k + 1) % len(poly)]
        ab = b - a
        t = np.clip(((px - a[0]) * ab[0] + (py - a[1]) * ab[1]) / max(ab @ ab, 1e-300), 0.0, 1.0)
        d = np.minimum(d, np.hypot(px - a[0] - t * ab[0], py - a[1] - t * ab[1]))
    return d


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

    def covered_polygon(self) -> np.ndarray:
        """The outline at the initial angle."""
        return self.cog + rotate(self.polygon - self.cog, self.angle)


def build_body(spec, index: int, l0: float, dummy_layers: int, fluid_density: float, from_lattice,
               wall_layers: int = 1) -> BodyGeometry:
    """The particles and mass properties of [[body]] number `index`. from_lattice(x0, x1, y0, y1) gives the
    lattice site centres (X, Y) covering a box, so that an upright body lies on the fluid's lattice."""
    where = f"body[{index}]"
    poly = outline(spec, where)
    area, centroid, polar = polygon_moments(poly)
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    from .geometry import cells, inside_polygon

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
    kind = np.where(layer[keep] <= wall_layers, WALL_KIND, DUMMY_KIND).astype(np.int32)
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
    return BodyGeometry(body_name(spec, index), x, kind, rest, poly, cog, angle, float(mass), float(inertia),
                        area, spec, shift)


class RigidBody:
    """One body's rigid motion on the host and its particles on the device (the thin Python layer)."""

    def __init__(self, geometry: BodyGeometry, index: np.ndarray, gravity, device):
        spec = geometry.spec
        self.name = geometry.name
        self.geometry = geometry
        self.device = device
        self.mass = geometry.mass
        self.inertia = geometry.inertia
        self.modes = tuple(getattr(spec, d) for d in DOFS)
        self._free = np.array(self.modes) == "free"
        # the outline's farthest point from the cog (m): the solver's wall check skips the outline while the cog is
        # farther than this from every wall
        self.reach = float(np.sqrt(((geometry.polygon - geometry.cog) ** 2).sum(axis=1)).max())
        self.amplitude = np.array([spec.amplitude[0], spec.amplitude[1], math.radians(spec.amplitude[2])])
        self.period = float(spec.period)
        self.q0 = np.array([geometry.cog[0], geometry.cog[1], geometry.angle])
        self.q = self.q0.copy()  # pose at the current time
        self.u = np.zeros(3)  # velocity at the last half step
        self.velocity = np.zeros(3)  # velocity at the current time (output)
        self.gravity = np.array([gravity[0], gravity[1]], dtype=float)
        self.force = np.zeros(2)
        self.torque = 0.0  # fluid torque about the cog, pressure and viscous
        self.torque_pressure = 0.0  # its pressure part: the buoyancy restoring moment M_B in still water
        self.index = wp.array(index.astype(np.int32), dtype=wp.int32, device=device)
        rest = np.zeros((len(index), 3), dtype=np.float32)
        rest[:, :2] = geometry.rest
        self.rest = wp.array(rest, dtype=wp.vec3, device=device)
        self.particle_force = wp.zeros(len(index), dtype=wp.vec3, device=device)
        self.particle_torque = wp.zeros(len(index), dtype=wp.vec2, device=device)

    @property
    def count(self) -> int:
        return self.index.shape[0]

    def outline(self) -> np.ndarray:
        """The polygon at the current pose q (m)."""
        g = self.geometry
        return self.q[:2] + rotate(g.polygon - g.cog, self.q[2])

    def prescribed(self, t: float) -> np.ndarray:
        return self.q0 + self.amplitude * math.sin(2 * math.pi * t / self.period)

    def drift(self, t: float, dt: float) -> None:
        """q(t + dt) and the velocity the particles move at during the step."""
        target = self.prescribed(t + dt)
        for d, mode in enumerate(self.modes):
            if mode == "free":
                self.q[d] += dt * self.u[d]
            elif mode == "fixed":
                self.u[d] = 0.0
                self.q[d] = self.q0[d]
            else:
                self.u[d] = (target[d] - self.q[d]) / dt
                self.q[d] = target[d]

    def step_values(self) -> tuple[tuple, tuple]:
        """What the step's kernels read of the body (mps_warp/upload.py): (cog x, cog y, angle) and (velocity x,
        velocity y, angular velocity)."""
        return tuple(float(c) for c in self.q), tuple(float(c) for c in self.u)

    def place(self, x: wp.array, v: wp.array, step_values: wp.array, slot: int) -> None:
        """The particles at the pose in step_values[slot] and moving at step_values[slot + 1] (`step_values`)."""
        wp.launch(bk.place_body, dim=self.count, device=self.device,
                  inputs=[self.index, self.rest, step_values, slot, x, v])

    def generalized_force(self) -> np.ndarray:
        return np.array([self.force[0] + self.mass * self.gravity[0], self.force[1] + self.mass * self.gravity[1],
                         self.torque])

    def kick(self, dt: float) -> None:
        """u(t + dt/2) from the force at t; the velocity at t is the mean of the two half steps."""
        accel = self.generalized_force() / np.array([self.mass, self.mass, self.inertia])
        before = self.u.copy()
        for d, mode in enumerate(self.modes):
            if mode == "free":
                self.u[d] += dt * accel[d]
        self.velocity = np.where(self._free, 0.5 * (before + self.u), before)

    def state(self) -> dict:
        return {"q": self.q.tolist(), "u": self.u.tolist(), "velocity": self.velocity.tolist(),
                "force": self.force.tolist(), "torque": self.torque, "torque_pressure": self.torque_pressure}

    def load_state(self, data: dict) -> None:
        self.q = np.array(data["q"], dtype=float)
        self.u = np.array(data["u"], dtype=float)
        self.velocity = np.array(data["velocity"], dtype=float)
        self.force = np.array(data["force"], dtype=float)
        self.torque = float(data["torque"])
        self.torque_pressure = float(data["torque_pressure"])


def integrate(body: RigidBody, torque_of_angle, dt: float, steps: int) -> np.ndarray:
    """Advance a body with a given torque law (no fluid), for tests: rows (t, angle, angular velocity)."""
    rows = []
    t = 0.0
    for _ in range(steps):
        body.drift(t, dt)
        t += dt
        body.force = np.zeros(2) - body.mass * body.gravity  # no net force
        body.torque = float(torque_of_angle(body.q[2]))
        body.kick(dt)
        rows.append((t, body.q[2], body.velocity[2]))
    return np.array(rows)
