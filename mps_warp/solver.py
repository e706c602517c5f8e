"""The MPS time step of the paper, assembled from the case as an ordered list of named stages.

    walls       moving walls to their prescribed position and velocity at t + dt [only with a wavemaker]
    bodies      floating bodies drift to t + dt, their particles placed (mps_warp/body.py) [only with [[body]]]
    neighbours  hash grid + neighbour list at the start positions (radius re_max + skin)
    viscosity   nu lap v (7)                                    [only if physics.viscosity > 0]
    predictor   v* = v + dt (g + nu lap v), x* = x + dt v*     (step a)
    collision   pairwise collision at x*, before the PPE sees n* [only if collision.enabled]
    density     number density n* (6) at x*
    surface     free-surface flags (11) or (12)-(13)
    divergence  div v* at x*                                    [only for the mixed source (10)]
    pressure    PPE assembly and CG solve, P = 0 on the surface (step b)
    body_forces the fluid's force and torque on each body, its velocity kicked    [only with [[body]]]
    corrector   v = v* - dt/rho grad P (5), x = x* + dt (v - v*) (step c)
    health      max |v|, non-finite or escaped particles, surface count
    gauges      water level at the wave gauges                [only with [[gauge]]]

A scene launches only the stages it needs; `Solver.stage_names` lists them.

Launch policy: on CUDA each run of consecutive stages that take nothing from the host but the step `dt` (all but
walls, bodies and body_forces, whose arguments are the step's poses) is captured in a CUDA graph the second time it
runs with the same arguments, and replayed from then on; the step then reads its diagnostics back once
(mps_warp/readback.py). Nothing inside a step waits for the host: the neighbour list's capacity is checked after
the step, which is taken again (from the saved state) in the rare step that outgrew it. On the CPU the same stages
run as plain launches.
"""

from __future__ import annotations

import math
import sys
import time as _time
from dataclasses import dataclass

import numpy as np
import warp as wp

from .body import RigidBody
from .errors import CaseError, SimulationError
from .kernels import body as bk
from .geometry import DUMMY, FLUID, KIND_NAMES, PISTON, build_particles, fluid_height, stroke_margin
from .kernels import gauges as gk
from .kernels import integration as ik
from .kernels import neighbours as nk
from .kernels import operators as ok
from .kernels import reorder as rk
from .kernels import shifting as shk
from .kernels import surface as sk
from .kernels import walls as wk
from .lattice import LatticeConstants
from .neighbours import NeighbourList
from .pressure import PressureSolver
from .readback import Readback
from .state import ParticleState
from .timestep import adaptive_dt, check_time_step
from .upload import PADDLE_SLOT, StepValues, body_slot
from .wavemaker import paddle_motion, still_water_depth

# Gauges: the water's top is the highest fluid particle within GAUGE_HALF_WIDTH spacings of the gauge whose number
# density is at least GAUGE_MIN_DENSITY n0 (a particle on a flat surface has about 0.67 n0, an isolated
# droplet of a few particles less than 0.4 n0), plus half a spacing.
LAST_GOOD_FIELDS = ("x", "v", "p", "n", "surface")
GAUGE_HALF_WIDTH = 1.0
GAUGE_MIN_DENSITY = 0.5
# Stages that run on the host and are never captured (none since 2026-12-16: the paddle's and the bodies' per-step
# values reach the kernels through mps_warp/upload.py).
HOST_STAGES: tuple[str, ...] = ()
# Launch policy switch (benchmarks turn it off to compare: bench/bench_step.py --no-capture).
CAPTURE_STEP = True
# Launch policy of the health check: this many threads, each over a strided share of the particles (measured 52.5 us
# launched plainly on the H100 paper tank, 2026-12-16; one thread and a contended float atomic per particle cost 247 us
# a step on the H200).
HEALTH_THREADS = 4096
WEIGHT_KINDS = {"non_singular": 0, "original": 1}
GRADIENTS = {"symmetric": ok.GRADIENT_SYMMETRIC, "minimum": ok.GRADIENT_MINIMUM,
             "symmetric_relative": ok.GRADIENT_SYMMETRIC_RELATIVE, "capped": ok.GRADIENT_CAPPED,
             "difference": ok.GRADIENT_DIFFERENCE}
CORRECTIONS = {"none": ok.CORRECTION_NONE, "surface": ok.CORRECTION_SURFACE, "all": ok.CORRECTION_ALL}
SURFACE_METHODS = {"density": sk.SURFACE_BY_DENSITY, "asymmetry": sk.SURFACE_BY_ASYMMETRY}


# The paper's symmetric gradient with a density or gradient radius under the Laplacian's (the usual pair: 2.1 l0 for
# the density and gradient, 4.0 l0 for the Laplacian) blew up in 90 and 225 spacings of water (t = 0.074 s and
# 0.024 s, H100) and ran at 45: cases deeper than this get a warning at the start. One radius, 5.0 / 5.0 / 3.1 and
# 3.1 / 5.0 / 3.1 (density / gradient / Laplacian) are stable there (docs/numerics.md).
DEEP_WATER_SPACINGS = 60


def deep_water_warnings(case, height: float) -> list[str]:
    """Advice printed at the start of a run for a scheme known to fail at the case's depth."""
    mps, rows = case.mps, height / case.spacing
    smaller = min(mps.re_density, mps.re_gradient)
    if mps.gradient == "symmetric" and smaller < mps.re_laplacian and rows > DEEP_WATER_SPACINGS:
        return [f"the water is {rows:.0f} spacings deep and mps.gradient = 'symmetric' has a density or gradient "
                f"radius under the Laplacian's (re_density {mps.re_density:g}, re_gradient {mps.re_gradient:g}, "
                f"re_laplacian {mps.re_laplacian:g} l0): 2.1 / 2.1 / 4.0 blew up at 90 and 225 spacings "
                f"(docs/numerics.md); one radius (3.1 l0 for all three) ran the paper's 225-spacing tank to 10 s"]
    return []


@dataclass
class StepInfo:
    """Diagnostics of one step (one row of results.h5 `steps/`)."""

    step: int
    time: float  # simulated time at the end of the step [s]
    dt: float
    cg_iterations: int
    cg_residual: float  # true relative residual
    max_velocity: float  # largest fluid speed [m/s]
    surface_count: int  # fluid particles flagged as surface
    wall_time: float  # seconds since the run started
    gauges: tuple = ()  # surface elevation at each gauge [m], NaN where no water is found
    paddle: float = float("nan")  # wavemaker position [m]
    bodies: tuple = ()  # per body: (x, y, angle, vx, vy, omega, fx, fy, torque, torque_pressure)


class StageTimer:
    """Per-stage wall time, synchronising the device around each stage (benchmarks only)."""

    def __init__(self):
        self.seconds: dict[str, float] = {}

    def __call__(self, name, fn, dt, device):
        wp.synchronize_device(device)
        t0 = _time.perf_counter()
        fn(dt)
        wp.synchronize_device(device)
        self.seconds[name] = self.seconds.get(name, 0.0) + _time.perf_counter() - t0


class Solver:
    def __init__(self, case, device=None):
        self.case = case
        self.device = wp.get_device(device)
        self.particles = build_particles(case)
        height = fluid_height(self.particles, case.spacing)
        check_time_step(case, height)
        self.warnings = deep_water_warnings(case, height)
        l0 = case.spacing
        mps = case.mps
        self.weight_kind = WEIGHT_KINDS[mps.weight]
        self.list_radius = (max(mps.re_density, mps.re_laplacian, mps.re_gradient) + mps.neighbour_skin) * l0
        self.lattice = LatticeConstants.compute(case.physics.dimensions, l0, mps.re_density * l0,
                                                mps.re_laplacian * l0, self.list_radius, mps.weight,
                                                mps.re_gradient * l0)
        count = self.particles.count
        self.state = ParticleState.from_particles(self.particles, self.device)
        self.nlist = NeighbourList(count, self.list_radius, int(self.lattice.lattice_neighbours * 1.3) + 8,
                                   self.particles.lower, self.particles.upper, self.device,
                                   skin=mps.neighbour_skin * l0, reuse=mps.reuse_neighbours)
        self.motion = paddle_motion(case)
        # The multigrid's cells cover the tank up to its walls' top, not an open tank's spray headroom (4 tank
        # heights), and reach behind the paddle only as far as its motion does, not the domain's generous margin
        # (2 tank widths, geometry.stroke_margin): particles outside are clamped into the edge cells, which keeps
        # the preconditioner valid.
        grid_lower, grid_upper = self.particles.lower.copy(), self.particles.upper.copy()
        grid_upper[1] = min(grid_upper[1], case.tank.height - self.particles.lower[1])
        if self.motion is not None:
            grid_lower[0] += stroke_margin(case) - min(self.motion.reach(), stroke_margin(case))
        self.pressure = PressureSolver(case, self.lattice, count, self.device, self.weight_kind,
                                       lower=grid_lower, upper=grid_upper)
        self.gravity = wp.vec3(*case.physics.gravity, 0.0)
        self.g = float(math.hypot(*case.physics.gravity))
        # the largest acceleration of the tank's frame gravity: g plus a swaying tank's (frame_gravity)
        sway = case.tank.sway_amplitude * (2 * math.pi / case.tank.sway_period) ** 2 if case.tank.sway_amplitude else 0
        self.largest_acceleration = self.g + sway
        zeros3 = lambda: wp.zeros(count, dtype=wp.vec3, device=self.device)  # noqa: E731
        self.acc = zeros3()  # viscous acceleration (stays zero without viscosity)
        self.grad = zeros3()
        self.div = wp.zeros(count, dtype=float, device=self.device)
        self.dv = zeros3() if case.collision.enabled else None
        self.shift = zeros3() if case.shifting.enabled else None
        self.speed2 = wp.zeros(1, dtype=float, device=self.device)
        self.counts = wp.zeros(2, dtype=wp.int32, device=self.device)  # [bad particles, surface particles]
        if self.motion is not None:
            self.group = wp.array(self.particles.group, dtype=wp.int32, device=self.device)
            self.rest = wp.array(self.particles.x.astype(np.float32), dtype=wp.vec3, device=self.device)
        self.gauge_names = [g.name or f"g{k}" for k, g in enumerate(case.gauge)]
        if case.gauge:
            for k, g in enumerate(case.gauge):
                if not 0 < g.x < case.tank.width:
                    raise CaseError(f"gauge[{k}].x = {g.x:g} m is outside the tank (0, {case.tank.width:g}) m")
                self._check_gauge_in_water(k, g.x)
            self.gauge_x = wp.array([g.x for g in case.gauge], dtype=float, device=self.device)
            self.gauge_top = wp.zeros(len(case.gauge), dtype=float, device=self.device)
            self.still_level = still_water_depth(case)
        self.bodies = [RigidBody(g, idx, case.physics.gravity, self.device)
                       for g, idx in zip(self.particles.bodies, self.particles.body_index)]
        # P_cap of the 'capped' gradient (Pa): rho |g| repulsion_cap l0
        self.repulsion_cap = float(case.physics.density * self.g * mps.repulsion_cap * l0)
        self.lower = wp.vec3(*self.particles.lower)
        self.upper = wp.vec3(*self.particles.upper)
        self.step_values = StepValues(body_slot(len(self.bodies)), self.device)
        # (name, stage) in order. Run them through step(): a stage called alone reads the paddle's and the bodies'
        # values as the last step's _prepare and upload left them (mps_warp/upload.py)
        self.stages = self._assemble_stages()
        # launched before the stages, in the same graph: the copies that let a failed step be undone, and the
        # host's per-step values
        self._prologue = [("save", self._save_device_state)]
        if self.motion is not None or self.bodies:
            self._prologue.append(("upload", lambda dt: self.step_values.upload()))
        self.segments = self._segments()
        self._graphs: dict[int, tuple] = {}  # segment -> (key, captured graph)
        self._seen: dict[int, tuple] = {}  # segment -> key of its last uncaptured run
        self.capture = CAPTURE_STEP and self.device.is_cuda and wp.is_conditional_graph_supported()
        self.readback = self._readback()
        self.time = 0.0
        self.step_count = 0
        self.max_speed = 0.0
        self.timer: StageTimer | None = None
        self._last_good = None
        self._copies_taken = False
        self.retaken_steps = 0  # steps taken again (the list outgrown or outrun)
        self._sort = None  # radix-sort buffers of reorder()
        self._scratch: dict = {}  # gather buffers of apply_permutation()
        self._stepping = False
        self._started = _time.perf_counter()

    # -- assembly -----------------------------------------------------------------------------------
    def _assemble_stages(self):
        case = self.case
        stages = [("walls", self.walls)] if self.motion is not None else []
        if self.bodies:
            stages.append(("bodies", self.move_bodies))
        stages.append(("neighbours", self.neighbours))
        if case.physics.viscosity > 0:
            stages.append(("viscosity", self.viscosity))
        stages.append(("predictor", self.predictor))
        if case.collision.enabled:
            stages.append(("collision", self.collision))
        stages += [("density", self.density), ("surface", self.surface)]
        if case.ppe.source == "mixed":
            stages.append(("divergence", self.divergence))
        stages += [("pressure_assembly", self.pressure_assembly), ("pressure_solve", self.pressure_solve)]
        if self.bodies:
            stages.append(("body_forces", self.body_forces))
        stages.append(("corrector", self.corrector))
        if case.shifting.enabled:
            stages.append(("shifting", self.shifting))
        stages.append(("health", self.health))
        if case.gauge:
            stages.append(("gauges", self.gauges))
        return stages

    def _segments(self) -> list[tuple[bool, list]]:
        """The stages in runs: (capturable, [(name, stage), ...]), a host stage alone in its run."""
        out = []
        for name, stage in self._prologue + self.stages:
            capturable = name not in HOST_STAGES
            if out and capturable and out[-1][0]:
                out[-1][1].append((name, stage))
            else:
                out.append((capturable, [(name, stage)]))
        return out

    def _readback(self) -> Readback:
        """What the host reads after each step, in one synchronisation."""
        r = Readback(self.device)
        r.add("counts", self.counts)
        r.add("speed2", self.speed2)
        r.add("most", self.nlist.most)
        r.add("moved_hits", self.nlist.hits)
        r.add("cg_flags", self.pressure.cg.flags)
        r.add("cg_dots", self.pressure.cg.dots)
        if self.case.gauge:
            r.add("gauge_top", self.gauge_top)
        for k, b in enumerate(self.bodies):
            r.add(f"force{k}", b.particle_force)
            r.add(f"torque{k}", b.particle_torque)
        return r

    def _check_gauge_in_water(self, k: int, x: float) -> None:
        """A gauge needs water under it at the start (not over the dry part of a beach): fluid particles within
        its reading half-width."""
        fluid_x = self.particles.x[self.particles.kind == FLUID, 0]
        if not (np.abs(fluid_x - x) <= GAUGE_HALF_WIDTH * self.case.spacing).any():
            half = 0.5 * self.case.spacing
            raise CaseError(f"gauge[{k}].x = {x:g} m has no water under it at the start; the water spans "
                            f"x = {fluid_x.min() - half:.6g} .. {fluid_x.max() + half:.6g} m "
                            "(a gauge over the dry beach reads nothing)")

    @property
    def stage_names(self) -> list[str]:
        return [name for name, _ in self.stages]

    def _launch(self, kernel, inputs):
        wp.launch(kernel, dim=self.state.count, inputs=inputs, device=self.device)

    # -- stages -------------------------------------------------------------------------------------
    def _prepare(self, dt):
        """The host's part of the step (the thin Python layer): the paddle's offset and velocity at the step's end,
        the bodies' drift to their pose at the step's end; written for the step's kernels (mps_warp/upload.py)."""
        values = self.step_values
        if self.motion is not None:
            t = self.time + dt
            values.set(PADDLE_SLOT, (self.motion.position(t), 0.0, 0.0))
            values.set(PADDLE_SLOT + 1, (self.motion.velocity(t), 0.0, 0.0))
        for k, b in enumerate(self.bodies):
            b.drift(self.time, dt)
            pose, rate = b.step_values()
            values.set(body_slot(k), pose)
            values.set(body_slot(k) + 1, rate)

    def walls(self, dt):
        self._launch(wk.move_group, [self.group, self.rest, PISTON, self.step_values.device_array, PADDLE_SLOT,
                                     self.state.x, self.state.v])

    def move_bodies(self, dt):
        for k, b in enumerate(self.bodies):
            b.place(self.state.x, self.state.v, self.step_values.device_array, body_slot(k))

    def body_forces(self, dt):
        """Pressure (and viscous) force of the fluid on each body's particles at the predicted positions. Launches
        only: the host reads them with the step's other diagnostics and kicks the bodies (`_kick_bodies`)."""
        s, nl, L, c = self.state, self.nlist, self.lattice, self.case
        volume = c.spacing ** c.physics.dimensions
        viscous = c.physics.density * volume * c.physics.viscosity * L.laplacian_coefficient
        for k, b in enumerate(self.bodies):
            wp.launch(bk.fluid_force_on_body, dim=b.count, device=self.device,
                      inputs=[b.index, s.x, s.v, s.p, s.kind, nl.neighbours, nl.count, L.re_gradient,
                              self.weight_kind, volume * L.pressure_gradient_coefficient,
                              int(self.pressure.dummy_pressure), L.re_laplacian, viscous,
                              self.step_values.device_array, body_slot(k), b.particle_force, b.particle_torque])

    def _kick_bodies(self, dt, values: dict) -> None:
        """At the end of a step: sum each body's particle forces (float64, on the host, deterministic) and kick
        its free degrees of freedom; the next step's drift uses the new velocity."""
        frame = self.frame_gravity(self.time)
        for k, b in enumerate(self.bodies):
            force = values[f"force{k}"].astype(np.float64).sum(axis=0)
            torque = values[f"torque{k}"].astype(np.float64).sum(axis=0)
            b.force = force[:2]
            b.torque_pressure, b.torque = float(torque[0]), float(torque[1])
            b.gravity = np.array([frame[0], frame[1]], dtype=float)
            b.kick(dt)

    def gauges(self, dt):
        s = self.state
        self.gauge_top.fill_(-1.0e30)
        self._launch(gk.water_top, [s.x, s.kind, s.n, GAUGE_MIN_DENSITY * self.lattice.n0, self.gauge_x,
                                    GAUGE_HALF_WIDTH * self.case.spacing, self.gauge_top])

    def neighbours(self, dt):
        # the hash grid every step, the list only when stale; its capacity is checked after the step (step())
        self.nlist.update(self.state.x, self.state.v, dt, self.largest_acceleration)

    def viscosity(self, dt):
        s, nl, L = self.state, self.nlist, self.lattice
        coefficient = self.case.physics.viscosity * L.laplacian_coefficient
        self._launch(ok.viscous_acceleration, [s.x, s.v, s.kind, nl.neighbours, nl.count, L.re_laplacian,
                                               self.weight_kind, coefficient, self.acc])

    def predictor(self, dt):
        s = self.state
        self._launch(ik.predict, [s.kind, self.acc, self.frame_gravity(self.time + 0.5 * dt), dt, s.x, s.v])
        if not self.case.collision.enabled:
            self.nlist.check(s.x, 0)  # the positions the density, surface, PPE and gradient read the list at

    def frame_gravity(self, t: float) -> wp.vec3:
        """Gravity in the tank's frame: g, minus the acceleration of a swaying tank (tank.sway_amplitude)."""
        tank = self.case.tank
        if tank.sway_amplitude == 0:
            return self.gravity
        omega = 2 * math.pi / tank.sway_period
        return wp.vec3(self.gravity[0] + tank.sway_amplitude * omega**2 * math.sin(omega * t), self.gravity[1], 0.0)

    def density(self, dt):
        s, nl, L = self.state, self.nlist, self.lattice
        self._launch(nk.number_density, [s.x, nl.neighbours, nl.count, L.re_density, self.weight_kind, s.n])

    def surface(self, dt):
        s, nl, L, c = self.state, self.nlist, self.lattice, self.case.surface
        if c.method == "density":
            low, high = c.beta, c.beta
        else:
            low, high = c.lower, c.upper
        self._launch(sk.free_surface, [s.x, s.kind, s.n, nl.neighbours, nl.count, L.re_density, self.weight_kind,
                                       SURFACE_METHODS[c.method], L.n0, low, high, L.surface_coefficient,
                                       c.alpha * L.f0, s.surface])

    def divergence(self, dt):
        s, nl, L = self.state, self.nlist, self.lattice
        self._launch(ok.velocity_divergence, [s.x, s.v, nl.neighbours, nl.count, L.re_gradient, self.weight_kind,
                                              L.pressure_gradient_coefficient, self.div])

    def pressure_assembly(self, dt):
        self.pressure.assemble(self.state, self.nlist, self.div, dt)

    def pressure_solve(self, dt):
        self.pressure.solve(self.state)

    def corrector(self, dt):
        s, nl, L = self.state, self.nlist, self.lattice
        self._launch(ok.pressure_gradient, [s.x, s.p, s.kind, nl.neighbours, nl.count, L.re_gradient,
                                            self.weight_kind, L.pressure_gradient_coefficient,
                                            GRADIENTS[self.case.mps.gradient], int(self.pressure.dummy_pressure),
                                            CORRECTIONS[self.case.mps.gradient_correction], s.surface,
                                            self.repulsion_cap, self.grad])
        self._launch(ik.correct, [s.kind, self.grad, self.case.physics.density, dt, s.x, s.v])
        self.nlist.check(s.x, 1)  # the positions shifting reads the list at

    def shifting(self, dt):
        s, nl, L, c = self.state, self.nlist, self.lattice, self.case.shifting
        l0 = self.case.spacing
        self._launch(shk.shifting_displacement, [s.x, s.v, s.kind, s.surface, s.n, nl.neighbours, nl.count,
                                                 L.re_density, self.weight_kind, L.surface_coefficient,
                                                 c.coefficient * l0, dt, c.near_surface * L.n0,
                                                 c.max_displacement * l0, c.minimum_speed, self.shift])
        self._launch(shk.apply_shift, [s.kind, self.shift, s.x])

    def collision(self, dt):
        s, nl, c = self.state, self.nlist, self.case.collision
        self._launch(ik.collision_impulse, [s.x, s.v, s.kind, nl.neighbours, nl.count,
                                            c.distance * self.case.spacing, c.restitution, self.dv])
        self._launch(ik.apply_collision, [s.kind, self.dv, dt, s.x, s.v])
        self.nlist.check(s.x, 0)  # the positions the density, surface, PPE and gradient read the list at

    def health(self, dt):
        s = self.state
        self.speed2.zero_()
        self.counts.zero_()
        threads = min(s.count, HEALTH_THREADS)
        wp.launch(ik.health, dim=threads, device=self.device,
                  inputs=[s.x, s.v, s.kind, s.surface, self.lower, self.upper, threads, self.speed2, self.counts])

    # -- the step -----------------------------------------------------------------------------------
    def next_dt(self) -> float:
        """The step about to be taken; raises if the fixed step would break the neighbour list's skin."""
        case = self.case
        if case.time.adaptive:
            dt = adaptive_dt(case, self.max_speed, self.g)
        else:
            dt = case.time.dt
        # Reach the end time without a sliver of a step: the PPE's density term scales with 1/dt^2, so a step
        # much shorter than the others gives a pressure far off the others (measured: +6 % on a time average).
        remaining = case.time.end - self.time
        if remaining <= 1e-12 * case.time.end:
            raise SimulationError(f"the run is at its end time, t = {self.time:.6g} s: no step left to take",
                                  step=self.step_count, time=self.time)
        if remaining < dt * (1 + 1e-6):
            dt = max(remaining, 1e-12)
        elif remaining < 2 * dt:
            dt = 0.5 * remaining
        reach = (self.max_speed + self.g * dt) * dt / case.spacing
        if reach > 0.5 * case.mps.neighbour_skin:
            raise SimulationError(
                f"step {self.step_count + 1}, t = {self.time:.6g} s: runaway velocity: max |v| = "
                f"{self.max_speed:.4g} m/s moves a particle {reach:.3g} l0 in one step, more than half the "
                f"neighbour skin ({case.mps.neighbour_skin:g} l0); lower time.dt, raise mps.neighbour_skin or "
                f"set time.adaptive = true", step=self.step_count + 1, time=self.time)
        return dt

    def step(self) -> StepInfo:
        dt = self.next_dt()
        self._save_last_good()
        self._run_stages(dt)
        values = self.readback.fetch()
        most = int(values["most"][0])
        if not self.nlist.fits(most) or self.nlist.outrun(values["moved_hits"]):
            # A particle has more neighbours than the list holds (grow it), or two particles moved the skin together
            # since the list was built (build it anew): take the step again from the saved state with a new list,
            # built at the step's start positions.
            self.restore_last_good()  # the multigrid's build counter too: the retaken step decides as the first did
            self._stepping = True
            if not self.nlist.fits(most):
                self.nlist.grow(most)
            else:
                self.nlist.invalidate()
            self.retaken_steps += 1
            self._run_stages(dt)
            values = self.readback.fetch()
            where = f"step {self.step_count + 1}, t = {self.time:.6g} s"
            if not self.nlist.fits(int(values["most"][0])):
                raise SimulationError(f"{where}: the neighbour list outgrew its new capacity "
                                      f"({self.nlist.capacity}) on the retaken step", step=self.step_count + 1,
                                      time=self.time)
            if self.nlist.outrun(values["moved_hits"]):
                skin = self.case.mps.neighbour_skin
                raise SimulationError(
                    f"{where}: two particles moved the neighbour skin ({skin:g} l0) between them within one step, "
                    f"with the list built at the step's start (a collision or the pressure's correction moved them "
                    f"further than their speed says); lower time.dt or raise mps.neighbour_skin",
                    step=self.step_count + 1, time=self.time)
        self.time += dt
        self.step_count += 1
        info = self._check(dt, values)
        self._stepping = False
        every = self.case.particles.reorder_every
        if every and self.step_count % every == 0:  # after the step's checks, so a failed step never sees it
            self.reorder()
        return info

    def _run_stages(self, dt: float) -> None:
        self._prepare(dt)
        self._copies_taken = True  # the prologue's copies are the first launch: every later change comes after them
        if self.timer is not None:
            for name, stage in self._prologue + self.stages:
                self.timer(name, stage, dt, self.device)
            return
        for k, (capturable, stages) in enumerate(self.segments):
            if capturable and self.capture and self._launch_captured(k, stages, dt):
                continue
            for _, stage in stages:
                stage(dt)

    def _graph_key(self, dt: float) -> tuple:
        """What a captured graph holds besides the arrays allocated once: the step, the frame's gravity, and the
        arrays that are reallocated when the neighbour list grows."""
        g = self.frame_gravity(self.time + 0.5 * dt)
        p = self.pressure
        return (dt, tuple(g), self.nlist.grown, self.nlist.neighbours.ptr, p.coef.ptr, p.row.ptr, id(p.multigrid))

    def _launch_captured(self, k: int, stages, dt: float) -> bool:
        """Replay segment k's graph; capture it when it runs with the same arguments twice in a row (a first run
        is plain: it loads the kernels and sizes the sorts' scratch memory). False: run it plainly."""
        key = self._graph_key(dt)
        builds_grid = any(name == "neighbours" for name, _ in stages)
        if builds_grid and NeighbourList.last_built is not self.nlist:
            # another hash grid was built since this one (another solver in the process): Warp's shared grid
            # descriptor no longer holds ours, so the graphs that build ours must be captured again
            self._graphs.clear()
            self._seen.clear()
        held = self._graphs.get(k)
        if held is None or held[0] != key:
            if self._seen.get(k) != key:
                self._seen[k] = key
                return False
            try:
                with wp.ScopedCapture(device=self.device) as capture:
                    for _, stage in stages:
                        stage(dt)
            except Exception as error:  # noqa: BLE001 - any capture failure falls back to plain launches
                self.capture = False
                message = (f"the step could not be captured in a CUDA graph ({error}); it runs as plain launches "
                           "(slower, the same results)")
                self.warnings.append(message)
                print(f"mps-warp: warning: {message}", file=sys.stderr)
                return False
            held = self._graphs[k] = (key, capture.graph)
        wp.capture_launch(held[1])
        if builds_grid:
            NeighbourList.last_built = self.nlist
        return True

    # -- memory order -------------------------------------------------------------------------------
    def reorder(self) -> None:
        """Sort the particles in memory by the cell (of the neighbour list's radius) they are in, column by
        column: a particle's neighbours then sit in a few runs of nearby slots. Every per-particle array that
        lives from step to step moves with them; `state.id` keeps each particle's initial index."""
        n, h = self.state.count, self.list_radius
        nx, ny = (max(1, int(math.ceil((self.particles.upper[d] - self.particles.lower[d]) / h))) for d in range(2))
        if self._sort is None:
            self._sort = (wp.zeros(2 * n, dtype=wp.int32, device=self.device),
                          wp.zeros(2 * n, dtype=wp.int32, device=self.device))
        keys, values = self._sort
        wp.launch(rk.cell_keys, dim=n, device=self.device,
                  inputs=[self.state.x, self.lower, 1.0 / h, nx, ny, keys, values])
        wp.utils.radix_sort_pairs(keys, values, n, end_bit=max(1, (nx * ny).bit_length()))
        self.apply_permutation(values[:n])

    def initial_order(self, values: np.ndarray) -> np.ndarray:
        """A host copy of a per-particle array, put back in the initial order (geometry.Particles's)."""
        out = np.empty_like(values)
        out[self.state.id.numpy()] = values
        return out

    def apply_permutation(self, perm: wp.array) -> None:
        """Move particle perm[k] to slot k in every per-particle array that outlives a step, renumber the
        indices that point at particles (dummy parents, body particle lists). The arrays keep their memory
        (captured graphs and recorded launches stay valid)."""
        n, d = self.state.count, self.device
        scratch = self._scratch  # one array per dtype (and the inverse), allocated at the first reorder
        if "inverse" not in scratch:
            scratch["inverse"] = wp.empty(n, dtype=wp.int32, device=d)
        inverse = scratch["inverse"]
        wp.launch(rk.invert, dim=n, device=d, inputs=[perm, inverse])
        st = self.state
        arrays = [st.x, st.v, st.p, st.n, st.surface, st.kind, st.id]
        if self.motion is not None:
            arrays += [self.group, self.rest]
        for a in arrays:
            if a.dtype not in scratch:
                scratch[a.dtype] = wp.empty_like(a)
            moved = scratch[a.dtype]
            wp.launch(rk.gather, dim=n, device=d, inputs=[a, perm, moved])
            wp.copy(a, moved)
        moved = scratch[wp.int32]
        wp.launch(rk.gather_index, dim=n, device=d, inputs=[st.parent, perm, inverse, moved])
        wp.copy(st.parent, moved)
        for b in self.bodies:
            wp.launch(rk.renumber, dim=b.count, device=d, inputs=[b.index, inverse])
        self.nlist.invalidate()  # its indices are the old order's
        self.pressure.invalidate_preconditioner()  # so are the multigrid's cells

    def _save_last_good(self) -> None:
        """The host's state before a step (restore_last_good undoes the step); the device fields are copied by the
        step's first launch (`_save_device_state`, in the step's graph)."""
        s = self.state
        if self._last_good is None:
            self._last_good = {name: wp.empty_like(getattr(s, name)) for name in LAST_GOOD_FIELDS}
        self._last_good_clock = (self.time, self.step_count, self.max_speed)
        self._last_good_bodies = [b.state() for b in self.bodies]
        self._copies_taken = False
        self._stepping = True

    def _save_device_state(self, dt) -> None:
        """Device copies of the fields a step changes, and of the multigrid's build counter (capturable)."""
        for name, copy in self._last_good.items():
            wp.copy(copy, getattr(self.state, name))
        self.pressure.save_schedule()

    def restore_last_good(self) -> bool:
        """After a failed step: put back the state from before it. False if the failure came before the step
        changed anything (the state is then good as it is)."""
        if not self._stepping or self._last_good is None:
            return False
        if self._copies_taken:
            for name, copy in self._last_good.items():
                wp.copy(getattr(self.state, name), copy)
            self.pressure.restore_schedule()
        self.time, self.step_count, self.max_speed = self._last_good_clock
        for b, saved in zip(self.bodies, self._last_good_bodies):
            b.load_state(saved)
        self._stepping = False
        return True

    def _check(self, dt, values: dict) -> StepInfo:
        bad, surface = (int(c) for c in values["counts"])
        self.max_speed = float(np.sqrt(values["speed2"][0]))
        solve = self.pressure.cg.result_of(values["cg_flags"], values["cg_dots"])
        where = f"step {self.step_count}, t = {self.time:.6g} s"
        if bad:
            raise SimulationError(f"{where}: {bad} particle(s) {self._describe_bad()}", step=self.step_count,
                                  time=self.time)
        if not solve.converged:
            raise SimulationError(
                f"{where}: the pressure solve did not converge: true relative residual {solve.residual:.3e} after "
                f"{solve.iterations} iterations (ppe.tolerance = {self.case.ppe.tolerance:g}, ppe.max_iterations = "
                f"{self.case.ppe.max_iterations})", step=self.step_count, time=self.time)
        gauges = ()
        if self.case.gauge:
            top = values["gauge_top"].astype(float)
            gauges = tuple(np.where(top > -1e29, top + 0.5 * self.case.spacing - self.still_level, np.nan))
        paddle = self.motion.position(self.time) if self.motion is not None else float("nan")
        self._kick_bodies(dt, values)
        bodies = tuple((*b.q, *b.velocity, *b.force, b.torque, b.torque_pressure) for b in self.bodies)
        for b, row in zip(self.bodies, bodies):
            if not np.all(np.isfinite(row)):
                raise SimulationError(f"{where}: body {b.name} has a non-finite pose or force: {row}",
                                      step=self.step_count, time=self.time)
            self._check_body_clear(b, where)
        return StepInfo(self.step_count, self.time, dt, solve.iterations, solve.residual, self.max_speed,
                        surface, _time.perf_counter() - self._started, gauges, paddle, bodies)

    def _check_body_clear(self, b, where: str) -> None:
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
                f"modelled", step=self.step_count, time=self.time)

    def _describe_bad(self) -> str:
        x = self.state.x.numpy()
        v = self.state.v.numpy()
        finite = np.isfinite(x).all(axis=1) & np.isfinite(v).all(axis=1)
        lo, hi = self.particles.lower, self.particles.upper
        inside = ((x >= lo) & (x <= hi)).all(axis=1)
        kind, ids = self.state.kind.numpy(), self.state.id.numpy()
        wrong = np.flatnonzero(~(finite & inside) & (kind != DUMMY))
        i = int(wrong[0])
        what = "non-finite (NaN or Inf) position or velocity" if not finite[i] else "left the domain"
        return (f"went bad; first: {KIND_NAMES[int(kind[i])]} particle {int(ids[i])}, {what}, at x = "
                f"({x[i, 0]:.5g}, {x[i, 1]:.5g}) m, v = ({v[i, 0]:.4g}, {v[i, 1]:.4g}) m/s; domain "
                f"[{lo[0]:g}, {hi[0]:g}] x [{lo[1]:g}, {hi[1]:g}] m")
