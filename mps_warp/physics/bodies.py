"""Floating bodies in the step: each body's rigid motion on the host (the thin Python layer) and its particles on the
device, and `FloatingBodies`, the owner that brings them into the step.

Motion (per degree of freedom q = surge x, heave y, roll theta of the centre of gravity): leapfrog, second
order for a fixed step. The step from t to t + dt first drifts q(t + dt) = q(t) + dt u, with u the velocity at
t + dt/2, and places the body's particles there, moving at u (their velocity enters the PPE source). After the
pressure solve the fluid force Q(t + dt) on the body (pressure and viscous reaction, kernels/body.py) kicks
u += dt Q / m for the free degrees of freedom (m: mass, or roll inertia; gravity adds M g to surge and heave).
The first step starts from u = the initial velocity (zero), without the half kick of the initial force.
A fixed degree of freedom keeps its initial value; a prescribed one follows q0 + A sin(2 pi t / period).

The owner contributes the `bodies` stage (the particles placed at the drifted pose), the `body_forces` stage (the
fluid's force on each body particle), two upload slots per body (pose and velocity, runtime/upload.py), the
per-particle forces to the read-back, and after the step the kick, the check of the pose and the wall check.
"""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from ..errors import SimulationError
from ..kernels import body as bk
from ..runtime.state import Field, StateOwner
from ..scene.polygons import rotate
from .schemes import support

DOFS = ("surge", "heave", "roll")


def pressure_force_form(choice: str, gradient: str) -> str:
    """[[body]].pressure_force resolved: 'pair' (eq. (5)'s pair sum) or 'hull' (the hull's pressure integral);
    'auto' is 'pair' with the symmetric gradient, whose reaction it is pair by pair, and 'hull' otherwise."""
    if choice == "auto":
        return "pair" if gradient == "symmetric" else "hull"
    return choice


class RigidBody:
    """One body's rigid motion on the host and its particles on the device (the thin Python layer)."""

    def __init__(self, geometry: BodyGeometry, index: np.ndarray, gravity, device, gradient: str = "symmetric"):
        """gradient: the fluid's pressure-gradient form (mps.gradient), for pressure_force = 'auto'."""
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
        self.pressure_force = pressure_force_form(spec.pressure_force, gradient)
        if self.pressure_force == "hull":  # the hull's outline pieces, by body particle (kernels/body.py)
            faces = geometry.faces
            self.face_area = wp.array(faces.area.astype(np.float32), dtype=wp.vec3, device=device)
            self.face_offset = wp.array(faces.offset.astype(np.float32), dtype=wp.vec4, device=device)
            self.face_arm = wp.array(faces.arm.astype(np.float32), dtype=wp.vec2, device=device)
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
                  inputs=[self.index, self.rest, step_values, slot], outputs=[x, v])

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


class FloatingBodies(StateOwner):
    """The case's [[body]] tables in the step (none: no stages, no slots)."""

    def __init__(self, case, particles, state, nlist, lattice, upload, weight_kind: int, device, gravity_slot: int):
        """gravity_slot: the upload slot holding the frame's gravity at the step's middle (the solver's clock)."""
        self.case = case
        self.state = state
        self.nlist = nlist
        self.lattice = lattice
        self.upload = upload
        self.weight_kind = weight_kind
        self.device = device
        self.items = [RigidBody(g, idx, case.physics.gravity, device, case.mps.gradient)
                      for g, idx in zip(particles.bodies, particles.body_index)]
        self.density = float(case.physics.density)
        self.gravity_slot = gravity_slot
        self.slots = [upload.reserve(2) for _ in self.items]
        self.dummy_pressure = int(case.walls.dummy_pressure in ("wall", "hydrostatic"))
        volume = case.spacing ** case.physics.dimensions
        self.pressure_support = support(lattice.re_gradient, weight_kind, volume * lattice.pressure_gradient_coefficient)
        self.viscous_support = support(lattice.re_laplacian, weight_kind, case.physics.density * volume
                                       * case.physics.viscosity * lattice.laplacian_coefficient)

    def __iter__(self):
        return iter(self.items)

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, k: int) -> RigidBody:
        return self.items[k]

    def index(self, body: RigidBody) -> int:
        return self.items.index(body)

    # -- the state API --------------------------------------------------------------------------------
    def fields(self) -> dict[str, Field]:
        return {f"index{k}": Field(b.index, particle_index=True) for k, b in enumerate(self.items)}

    def host_state(self) -> dict:
        return {"bodies": [b.state() for b in self.items]}

    def load_host_state(self, state: dict) -> None:
        for b, saved in zip(self.items, state.get("bodies", [])):
            b.load_state(saved)

    # -- the step ---------------------------------------------------------------------------------------
    def move_stages(self) -> list:
        return [("bodies", self.move)] if self.items else []

    def force_stages(self) -> list:
        return [("body_forces", self.forces)] if self.items else []

    def add_readback(self, readback) -> None:
        for k, b in enumerate(self.items):
            readback.add(f"force{k}", b.particle_force)
            readback.add(f"torque{k}", b.particle_torque)

    def prepare(self, t: float, dt: float) -> None:
        """The host's part before the step: each body drifts to its pose at t + dt, written for the kernels."""
        for b, slot in zip(self.items, self.slots):
            b.drift(t, dt)
            pose, rate = b.step_values()
            self.upload.set(slot, pose)
            self.upload.set(slot + 1, rate)

    def move(self, dt) -> None:
        for b, slot in zip(self.items, self.slots):
            b.place(self.state.x, self.state.v, self.upload.device_array, slot)

    def forces(self, dt) -> None:
        """Pressure (and viscous) force of the fluid on each body's particles at the predicted positions. Launches
        only: the host reads them with the step's other diagnostics and kicks the bodies (`finish`)."""
        s = self.state
        nb = self.nlist.view(s.x, s.kind)
        for b, slot in zip(self.items, self.slots):
            if b.pressure_force == "hull":
                values = self.upload.device_array
                if self.dummy_pressure:
                    wp.launch(bk.hull_dummy_pressure, dim=b.count, device=self.device,
                              inputs=[b.index, s.kind, s.parent, s.x, self.density, values, self.gravity_slot],
                              outputs=[s.p])
                wp.launch(bk.hull_force_on_body, dim=b.count, device=self.device,
                          inputs=[b.index, nb, s.v, s.p, b.face_area, b.face_offset, b.face_arm, self.density,
                                  self.viscous_support, values, slot, self.gravity_slot],
                          outputs=[b.particle_force, b.particle_torque])
            else:
                wp.launch(bk.fluid_force_on_body, dim=b.count, device=self.device,
                          inputs=[b.index, nb, s.v, s.p, self.pressure_support, self.viscous_support,
                                  self.dummy_pressure, self.upload.device_array, slot],
                          outputs=[b.particle_force, b.particle_torque])

    def finish(self, dt: float, values: dict, gravity, where: str, step: int, time: float) -> tuple:
        """At the end of a step: sum each body's particle forces (float64, on the host, deterministic), kick its free
        degrees of freedom (the next step's drift uses the new velocity), check its pose and its clearance from
        the tank's walls. Returns each body's row of the step's diagnostics."""
        for k, b in enumerate(self.items):
            force = values[f"force{k}"].astype(np.float64).sum(axis=0)
            torque = values[f"torque{k}"].astype(np.float64).sum(axis=0)
            b.force = force[:2]
            b.torque_pressure, b.torque = float(torque[0]), float(torque[1])
            b.gravity = np.array([gravity[0], gravity[1]], dtype=float)
            b.kick(dt)
        rows = tuple((*b.q, *b.velocity, *b.force, b.torque, b.torque_pressure) for b in self.items)
        for b, row in zip(self.items, rows):
            if not np.all(np.isfinite(row)):
                raise SimulationError(f"{where}: body {b.name} has a non-finite pose or force: {row}", step=step,
                                      time=time)
            self._check_clear(b, where, step, time)
        return rows

    def _check_clear(self, b: RigidBody, where: str, step: int, time: float) -> None:
        """Stop when a body's outline comes within a spacing of the tank's bottom or side walls: contact between
        a body and a wall is not modelled (the beach is not checked). The outline is computed only when the cog is
        within the body's reach of a wall plus a spacing (it is read every step, on the run's critical path)."""
        l0, tank = self.case.spacing, self.case.tank
        x, y = b.q[0], b.q[1]
        if min(y, x, tank.width - x) >= b.reach + l0:
            return
        outline = b.outline()
        gaps = {"bottom": outline[:, 1].min(), "left wall": outline[:, 0].min(),
                "right wall": tank.width - outline[:, 0].max()}
        wall, gap = min(gaps.items(), key=lambda item: item[1])
        if gap < l0:
            raise SimulationError(
                f"{where}: body {b.name} reached the tank's {wall} (gap {gap / l0:.2f} l0, cog at ({b.q[0]:.4g}, "
                f"{b.q[1]:.4g}) m, angle {math.degrees(b.q[2]):.3g} deg): contact between bodies and walls is not "
                f"modelled", step=step, time=time)
