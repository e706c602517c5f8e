"""The MPS time step of the paper, assembled from the case as an ordered list of named stages.

    walls       moving walls to their position and velocity at t + dt       [MovingWalls: only with a wavemaker]
    bodies      floating bodies drift to t + dt, their particles placed      [FloatingBodies: only with [[body]]]
    neighbours  cell list at the start positions; the list (radius re_max + skin) built again only when stale
    viscosity   nu lap v (7)                                                 [only if physics.viscosity > 0]
    predictor   v* = v + dt (g + nu lap v), x* = x + dt v*                   (step a)
    collision   pairwise collision at x*, before the PPE sees n*            [only if collision.enabled]
    density     number density n* (6) at x* (and the PPE density term's own, with ppe.density_weight = "wendland")
    surface     free-surface flags (11) or (12)-(13) (and the row under them, with ppe.density_surface_row)
    divergence  div v* at x*                                                 [only for the mixed source (10)]
    pressure_assembly, pressure_solve
                PPE assembly and preconditioned CG solve, P = 0 on the surface (step b)
    body_forces the fluid's force and torque on each body particle           [FloatingBodies: only with [[body]]]
    corrector   v = v* - dt/rho grad P (5), x = x* + dt (v - v*)             (step c)
    shifting    particle shifting after the corrector                       [only if shifting.enabled]
    health      largest |v|, non-finite or escaped particles, surface count
    gauges      water level at the wave gauges                               [Gauges: only with [[gauge]]]

A scene launches only the stages it needs; `Solver.stage_names` lists them. The concerns around the MPS stages are
owners with their own stages, read-back entries and upload slots: the moving walls (physics/walls.py), the floating
bodies (physics/bodies.py), the gauges (physics/gauges.py), and the launch policy with its rollback and retaken step
(runtime/capture.py: on CUDA the whole step is one graph, read back once). The solver's state is the state of its
owners (runtime/state.py): `state_dict()` / `load_state_dict()`.
"""

from __future__ import annotations

import contextlib
import math
import time as _time
from dataclasses import dataclass

import numpy as np
import warp as wp

from ..case.limits import check_density_term, check_time_step, deep_water_warnings
from ..errors import SimulationError
from ..kernels import integration as ik
from ..kernels import neighbours as nk
from ..kernels import operators as ok
from ..kernels import shifting as shk
from ..kernels import surface as sk
from ..kernels.codes import DUMMY, KIND_NAMES, WEIGHTS
from ..runtime.capture import StepRunner
from ..runtime.readback import Readback
from ..runtime.reorder import Reordering
from ..runtime.state import ParticleState, StateOwner
from ..runtime.upload import StepValues
from ..scene.lattice import LatticeConstants
from ..scene.particles import build_particles, fluid_height
from .bodies import FloatingBodies
from .clock import Clock
from .gauges import Gauges, check_gauges
from .neighbours import NeighbourList
from .pressure import PressureSolver
from .schemes import Schemes
from .walls import MovingWalls
from .wavemaker import paddle_motion

# Launch policy of the health check: this many threads, each over a strided share of the particles (one thread and
# a contended float atomic per particle were several times slower on a GPU; bench/NOTES.md).
HEALTH_THREADS = 4096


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
    wall_time: float  # seconds since the solver was made
    gauges: tuple = ()  # surface elevation at each gauge [m], NaN where no water is found
    paddle: float = float("nan")  # wavemaker position [m]
    bodies: tuple = ()  # per body: (x, y, angle, vx, vy, omega, fx, fy, torque, torque_pressure)


def check_case(case):
    """Every check of a case that needs no device, as the solver makes them (its particles, the time step, the
    wavemaker's motion, the gauges): CaseError naming the key if it fails. Returns (particles, warnings)."""
    particles = build_particles(case)
    height = fluid_height(particles, case.spacing)
    check_time_step(case, height)
    check_density_term(case)
    paddle_motion(case)
    check_gauges(case, particles)
    return particles, deep_water_warnings(case, height)


# ppe.density_surface_row: the reach [l0] within which a free-surface particle makes a particle one of the row under
# the surface (the lattice's nearest and diagonal sites; the next row lies 2 l0 down)
SURFACE_ROW_REACH = 1.5


def list_radius(case) -> float:
    """The neighbour list's radius [m]: the largest operator radius plus the skin."""
    mps = case.mps
    radii = [mps.re_density, mps.re_laplacian, mps.re_gradient]
    if case.ppe.density_weight == "wendland":
        radii.append(case.ppe.density_radius)
    return (max(radii) + mps.neighbour_skin) * case.spacing


def lattice_constants(case) -> LatticeConstants:
    """The operators' constants of a case."""
    mps, l0 = case.mps, case.spacing
    return LatticeConstants.compute(case.physics.dimensions, l0, mps.re_density * l0, mps.re_laplacian * l0,
                                    list_radius(case), mps.weight, mps.re_gradient * l0, case.ppe.density_weight,
                                    case.ppe.density_radius * l0)


class Solver:
    """One case on one device: `step()` advances it by one time step and returns the step's diagnostics.

    Bad input raises CaseError here, before anything runs; a step that fails raises SimulationError with the state
    from before it restorable (`restore_last_good`)."""

    def __init__(self, case, device=None, capture: bool = True, stream=None):
        """capture: the launch policy's CUDA graph (runtime/capture.py); False runs plain launches everywhere.
        stream: a CUDA stream (wp.Stream) of its own, for running beside other solvers on one GPU (physics/ensemble.py);
        None: the device's current stream."""
        self.case = case
        self.device = wp.get_device(device)
        self.stream = stream if self.device.is_cuda else None
        self.particles, self.warnings = check_case(case)
        self.lattice = lattice_constants(case)
        self.weight_kind = WEIGHTS[case.mps.weight]
        self.ops = Schemes.of(case, self.lattice)
        self.clock = Clock(case)
        self.state = ParticleState.from_particles(self.particles, self.device)
        self.nlist = self._neighbour_list()
        self.upload = StepValues(self.device)
        self.clock_slot = self.upload.reserve(2)  # (dt, 0, 0) and the frame's gravity at the step's middle
        self.walls = MovingWalls(case, self.particles, self.state, self.upload, self.device)
        self.bodies = FloatingBodies(case, self.particles, self.state, self.nlist, self.lattice, self.upload,
                                     self.weight_kind, self.device, gravity_slot=self.clock_slot + 1)
        self.gauges = Gauges(case, self.particles, self.state, self.lattice, self.device)
        self.upload.allocate()
        self.pressure = PressureSolver(case, self.lattice, self.particles.count, self.device, self.weight_kind,
                                       *self._multigrid_bounds())
        self.work = StageArrays(self.particles, self.device)
        self.frame = TankFrame(case)
        self.reordering = Reordering(self.particles.count, self.particles.lower, self.particles.upper,
                                     self.nlist.radius, self.device)
        self.owners: dict[str, StateOwner] = {"particles": self.state, "clock": self.clock, "neighbours": self.nlist,
                                              "pressure": self.pressure, "walls": self.walls, "bodies": self.bodies,
                                              "gauges": self.gauges}
        self._capture = capture
        self._assemble()
        if self.stream is not None:
            wp.synchronize_device(self.device)  # the arrays' initial values, set on the device's own stream

    def _neighbour_list(self) -> NeighbourList:
        mps, p = self.case.mps, self.particles
        skin = mps.neighbour_skin * self.case.spacing
        return NeighbourList(p.count, list_radius(self.case), int(self.lattice.lattice_neighbours * 1.3) + 8, p.lower, p.upper,
                             self.device, skin=skin, reuse=mps.reuse_neighbours, spacing=self.case.spacing)

    def _multigrid_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The multigrid's cells cover the tank up to its walls' top, not an open tank's spray headroom (4 tank
        heights), and reach behind the paddle only as far as its motion does, not the domain's generous margin
        (scene/particles.py stroke_margin): particles outside are clamped into the edge cells."""
        lower, upper = self.particles.lower.copy(), self.particles.upper.copy()
        upper[1] = min(upper[1], self.case.tank.height - self.particles.lower[1])
        lower[0] += self.walls.unused_margin()
        return lower, upper

    def add_owner(self, name: str, owner: StateOwner) -> None:
        """Another part with state (and, through an optional `stages()`, stages run after the health check), before
        the first step: its state then follows the rollback, checkpoints and reordering like the rest."""
        if self.clock.step_count or self.runner.last_good.stepping:
            raise RuntimeError("Solver.add_owner: only before the first step")
        self.owners[name] = owner
        self._assemble()

    def _assemble(self) -> None:
        self.stages = self._assemble_stages()
        readback = Readback(self.device, self.stream)
        readback.add("counts", self.work.counts)
        readback.add("speed2", self.work.speed2)
        readback.add("cg_flags", self.pressure.cg.flags)
        readback.add("cg_dots", self.pressure.cg.dots)
        for owner in (self.nlist, self.gauges, self.bodies):
            owner.add_readback(readback)
        prologue = [("upload", lambda dt: self.upload.upload())]
        self.runner = StepRunner(self.device, self.owners, self._prepare, prologue, self.stages, readback,
                                 self._graph_key, self._capture, retakers=(self.nlist,), stream=self.stream)
        self._started = _time.perf_counter()

    def _assemble_stages(self) -> list:
        """The paper's step in order (the module's docstring); an owner with nothing to do contributes nothing."""
        c = self.case

        def only(condition: bool, name: str, stage) -> list:
            return [(name, stage)] if condition else []

        extra = [stage for name, owner in self.owners.items() if name not in BUILT_IN
                 for stage in getattr(owner, "stages", list)()]
        return [
            *self.walls.stages(),
            *self.bodies.move_stages(),
            ("neighbours", self.neighbours),
            *only(c.physics.viscosity > 0, "viscosity", self.viscosity),
            ("predictor", self.predictor),
            *only(c.collision.enabled, "collision", self.collision),
            ("density", self.density),
            ("surface", self.surface),
            *only(c.ppe.source == "mixed", "divergence", self.divergence),
            ("pressure_assembly", self.pressure_assembly),
            ("pressure_solve", self.pressure_solve),
            *self.bodies.force_stages(),
            ("corrector", self.corrector),
            *only(c.shifting.enabled, "shifting", self.shifting),
            ("health", self.health),
            *self.gauges.stages(),
            *extra,
        ]

    @property
    def stage_names(self) -> list[str]:
        return [name for name, _ in self.stages]

    # -- the clock, for the run loop -----------------------------------------------------------------
    @property
    def time(self) -> float:
        return self.clock.time

    @property
    def step_count(self) -> int:
        return self.clock.step_count

    @property
    def max_speed(self) -> float:
        return self.clock.max_speed

    @property
    def capture(self) -> bool:
        return self.runner.capture

    @capture.setter
    def capture(self, enabled: bool) -> None:
        self._capture = enabled
        self.runner.capture = enabled

    @property
    def retaken_steps(self) -> int:
        return self.runner.retaken_steps

    # -- the state API --------------------------------------------------------------------------------
    def state_dict(self) -> dict[str, dict]:
        """Host copies of the whole state, by owner (a synchronising read)."""
        return {name: owner.state_dict() for name, owner in self.owners.items()}

    def load_state_dict(self, state: dict[str, dict]) -> None:
        """Put back what `state_dict` gave (a checkpoint's); a part that does not fit is a CaseError."""
        for name, owner in self.owners.items():
            owner.load_state_dict(state.get(name, {}), where=f"the checkpoint's {name} state")
        if self.stream is not None:
            wp.synchronize_device(self.device)

    def restore_last_good(self) -> bool:
        """After a failed step: put back the state from before it. False if the failure came before the step
        changed anything (the state is then good as it is)."""
        return self.runner.last_good.restore()

    # -- the step -------------------------------------------------------------------------------------
    def step(self) -> StepInfo:
        """One time step: its diagnostics, or SimulationError with the state from before it restorable."""
        self.begin_step()
        return self.end_step()

    def begin_step(self) -> None:
        """The first half of `step`: the step chosen, its host work done and its launches queued on the solver's
        stream, with its read-back; returns at once (other solvers' steps may be queued meanwhile)."""
        self._dt = self.clock.next_dt()
        with self._on_stream():
            self.runner.launch(self._dt)

    def end_step(self) -> StepInfo:
        """The second half: wait for the step's read-back, take it again if its neighbour list did not hold, check
        it and advance the clock."""
        clock, dt = self.clock, self._dt
        with self._on_stream():
            values = self.runner.collect(dt, clock.step_count + 1, clock.time)
            clock.advance(dt)
            info = self._finish(dt, values)
            self.runner.last_good.done()
            every = self.case.particles.reorder_every
            if every and clock.step_count % every == 0:  # after the step's checks, so a failed step never sees it
                self.reorder()
        return info

    def partial_step(self, until: str) -> float:
        """The next step's launches up to and including stage `until`, plainly and with no check (the state is left
        mid-step; for tests and diagnostics of a stage's output). Returns the step's dt."""
        if until not in self.stage_names:
            raise ValueError(f"no stage {until!r} in this scene; its stages: {', '.join(self.stage_names)}")
        dt = self.clock.next_dt()
        with self._on_stream():
            self._prepare(dt)
            self.upload.upload()
            for name, stage in self.stages:
                stage(dt)
                if name == until:
                    break
        return dt

    def _on_stream(self):
        """Launches inside go to the solver's own stream (a no-op without one)."""
        if self.stream is None:
            return contextlib.nullcontext()
        return wp.ScopedStream(self.stream, sync_enter=False, sync_exit=False)

    def _prepare(self, dt: float) -> None:
        """The host's part of the step (the thin Python layer), before its launches: the step dt and the frame's
        gravity, the paddle's offset and velocity at the step's end, the bodies' drift to their pose at the step's
        end (runtime/upload.py): the step's graph reads them all from the upload, so it holds for every step."""
        t = self.clock.time
        self.upload.set(self.clock_slot, (dt, 0.0, 0.0))
        self.upload.set(self.clock_slot + 1, tuple(self.frame.gravity(t + 0.5 * dt)))
        self.walls.prepare(self.clock.time, dt)
        self.bodies.prepare(self.clock.time, dt)

    def _graph_key(self, dt: float) -> tuple:
        """What the step's graph holds besides the arrays allocated once and the uploaded values: the arrays that
        are reallocated when the neighbour list grows."""
        p = self.pressure
        return (self.nlist.grown, self.nlist.neighbours.ptr, p.coef.ptr, p.row.ptr, id(p.multigrid))

    def _finish(self, dt: float, values: dict) -> StepInfo:
        """The step's checks and diagnostics from its read-back; raises SimulationError if it failed."""
        clock = self.clock
        bad, surface = (int(c) for c in values["counts"])
        clock.max_speed = float(np.sqrt(values["speed2"][0]))
        solve = self.pressure.cg.result_of(values["cg_flags"], values["cg_dots"])
        where, step, t = clock.where(ahead=0), clock.step_count, clock.time
        if bad:
            raise SimulationError(f"{where}: {bad} particle(s) {self._describe_bad()}", step=step, time=t)
        if not solve.converged:
            ppe = self.case.ppe
            raise SimulationError(
                f"{where}: the pressure solve did not converge: true relative residual {solve.residual:.3e} after "
                f"{solve.iterations} iterations (ppe.tolerance = {ppe.tolerance:g}, ppe.max_iterations = "
                f"{ppe.max_iterations})", step=step, time=t)
        gauges = self.gauges.elevations(values)
        paddle = self.walls.position(t)
        bodies = self.bodies.finish(dt, values, self.frame.gravity(t), where, step, t)
        return StepInfo(step, t, dt, solve.iterations, solve.residual, clock.max_speed, surface,
                        _time.perf_counter() - self._started, gauges, paddle, bodies)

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

    # -- memory order ---------------------------------------------------------------------------------
    def reorder(self) -> None:
        """Sort the particles in memory by the cell (of the neighbour list's radius) they are in; every per-particle
        field of the state moves with them (runtime/reorder.py), `state.id` keeps each one's initial index."""
        self.reordering.sort(self.state.x, self.owners.values())

    def apply_permutation(self, perm: wp.array) -> None:
        """Move particle perm[k] to slot k in every per-particle field of the state."""
        self.reordering.apply(perm, self.owners.values())

    def initial_order(self, values: np.ndarray) -> np.ndarray:
        """A host copy of a per-particle array, put back in the initial order (scene.Particles's)."""
        return self.state.initial_order(values)

    # -- the MPS stages -------------------------------------------------------------------------------
    def _launch(self, kernel, inputs, outputs=()) -> None:
        wp.launch(kernel, dim=self.state.count, inputs=inputs, outputs=list(outputs), device=self.device)

    def neighbours(self, dt):
        # the cell list every step, the list only when stale; whether it held is checked after the step
        self.nlist.update(self.state.x, self.state.v, self._clock(), self.frame.largest_acceleration)

    def _view(self):
        return self.nlist.view(self.state.x, self.state.kind)

    def _clock(self) -> tuple:
        """(the uploaded values, the clock's slot): where the step's kernels read dt and the frame's gravity."""
        return self.upload.device_array, self.clock_slot

    def viscosity(self, dt):
        self._launch(ok.viscous_acceleration, [self._view(), self.state.v, self.ops.viscosity], [self.work.acc])

    def predictor(self, dt):
        s = self.state
        self._launch(ik.predict, [s.kind, self.work.acc, *self._clock()], [s.x, s.v])
        if not self.case.collision.enabled:
            self.nlist.check(s.x, 0)  # the positions the density, surface, PPE and gradient read the list at

    def collision(self, dt):
        s, c = self.state, self.case.collision
        self._launch(ik.collision_impulse, [self._view(), s.v, c.distance * self.case.spacing, c.restitution],
                     [self.work.dv])
        self._launch(ik.apply_collision, [s.kind, self.work.dv, *self._clock()], [s.x, s.v])
        self.nlist.check(s.x, 0)  # the positions the density, surface, PPE and gradient read the list at

    def density(self, dt):
        if self.lattice.density_term_weight == "mps":
            self._launch(nk.number_density, [self._view(), self.ops.density], [self.state.n])
        else:  # the density term's own measure, in the same loop (ppe.density_weight)
            self._launch(nk.number_density_and_term, [self._view(), self.ops.density, self.lattice.re_density_term],
                         [self.state.n, self.work.n_term])

    def surface(self, dt):
        s = self.state
        self._launch(sk.free_surface, [self._view(), s.n, self.ops.surface, self.ops.surface_rule], [s.surface])
        if self.case.ppe.density_surface_row:  # (with the Wendland measure only: case/limits.py)
            self._launch(nk.density_term_under_surface, [self._view(), s.surface, SURFACE_ROW_REACH * self.case.spacing,
                                                         self.lattice.density_surface_boost], [self.work.n_term])

    def divergence(self, dt):
        self._launch(ok.velocity_divergence, [self._view(), self.state.v, self.ops.gradient], [self.work.div])

    def pressure_assembly(self, dt):
        n_term = self.state.n if self.lattice.density_term_weight == "mps" else self.work.n_term
        self.pressure.assemble(self.state, self.nlist, self.work.div, n_term, self._clock())

    def pressure_solve(self, dt):
        self.pressure.solve(self.state)

    def corrector(self, dt):
        s = self.state
        self._launch(ok.pressure_gradient, [self._view(), s.p, s.surface, self.ops.gradient,
                                            self.ops.gradient_scheme], [self.work.grad])
        self._launch(ik.correct, [s.kind, self.work.grad, self.case.physics.density, *self._clock()], [s.x, s.v])
        self.nlist.check(s.x, 1)  # the positions shifting reads the list at

    def shifting(self, dt):
        s = self.state
        self._launch(shk.shifting_displacement, [self._view(), s.v, s.surface, s.n, self.ops.shifting_support,
                                                 self.ops.shifting, *self._clock()], [self.work.shift])
        self._launch(shk.apply_shift, [s.kind, self.work.shift], [s.x])

    def health(self, dt):
        s, w = self.state, self.work
        w.speed2.zero_()
        w.counts.zero_()
        threads = min(s.count, HEALTH_THREADS)
        wp.launch(ik.health, dim=threads, device=self.device,
                  inputs=[s.x, s.v, s.kind, s.surface, w.lower, w.upper, threads], outputs=[w.speed2, w.counts])


BUILT_IN = ("particles", "clock", "neighbours", "pressure", "walls", "bodies", "gauges")


class StageArrays:
    """The stages' work arrays, rewritten at every step (not state): the viscous acceleration (zero without
    viscosity), the pressure gradient, the velocity divergence, the PPE density term's number density
    (ppe.density_weight = "wendland"; unused with "mps", whose term reads n), the collision's and the shifting's
    moves, and the health check's largest speed squared and counts [bad particles, surface particles] in the
    domain's bounds."""

    def __init__(self, particles, device):
        count = particles.count
        self.lower, self.upper = wp.vec3(*particles.lower), wp.vec3(*particles.upper)
        self.acc = wp.zeros(count, dtype=wp.vec3, device=device)
        self.grad = wp.zeros(count, dtype=wp.vec3, device=device)
        self.div = wp.zeros(count, dtype=float, device=device)
        self.n_term = wp.zeros(count, dtype=float, device=device)
        self.dv = wp.zeros(count, dtype=wp.vec3, device=device)
        self.shift = wp.zeros(count, dtype=wp.vec3, device=device)
        self.speed2 = wp.zeros(1, dtype=float, device=device)
        self.counts = wp.zeros(2, dtype=wp.int32, device=device)


class TankFrame:
    """Gravity in the tank's frame: g, minus the acceleration of a swaying tank (tank.sway_amplitude)."""

    def __init__(self, case):
        self.tank = case.tank
        self.g = wp.vec3(*case.physics.gravity, 0.0)
        sway = self.tank.sway_amplitude * (2 * math.pi / self.tank.sway_period) ** 2
        # the largest acceleration of the frame's gravity (for the neighbour list's reach)
        self.largest_acceleration = float(math.hypot(*case.physics.gravity)) + sway

    def gravity(self, t: float) -> wp.vec3:
        tank = self.tank
        if tank.sway_amplitude == 0:
            return self.g
        omega = 2 * math.pi / tank.sway_period
        return wp.vec3(self.g[0] + tank.sway_amplitude * omega**2 * math.sin(omega * t), self.g[1], 0.0)
