"""Blow-up diagnosis (issue 6): each failure stops the step with a message naming the step, time, what failed
and where; the state from before the failed step can be put back."""

import math
import os

import numpy as np
import pytest
import warp as wp

from support import CASES
from mps_warp.case import load_case
from mps_warp.errors import SimulationError
from mps_warp.scene.particles import FLUID
from mps_warp.physics.solver import Solver

HYDRO = os.path.join(CASES, "hydrostatic.toml")


def _solver(device, overrides=()):
    return Solver(load_case(HYDRO, list(overrides) + ["output.vtk=false"]), device)


def _set_particle(s, field, i, value):
    arr = getattr(s.state, field).numpy()
    arr[i] = value
    getattr(s.state, field).assign(wp.array(arr, dtype=getattr(s.state, field).dtype, device="cpu"))


def test_non_finite_velocity_is_diagnosed(device):
    s = _solver(device)
    s.step()
    i = int(np.flatnonzero(s.particles.kind == FLUID)[100])
    _set_particle(s, "v", i, [math.nan, 0.0, 0.0])
    with pytest.raises(SimulationError) as e:
        s.step()
    message = str(e.value)
    assert "step 2" in message and "non-finite" in message and "particle" in message and "at x = (" in message
    assert s.restore_last_good() and s.step_count == 1


def test_runaway_velocity_stops_the_step_that_outruns_the_list(device):
    """A particle given 10 m/s upwards (1 l0 per step, 2 x the skin) between steps: the host's check before the step
    does not know its speed yet, so the step's own check (mps_warp/neighbours.py `check`) finds it and any other
    particle moved the skin between them since the list was built, the step is taken again with a new list, and that
    still outruns it: the run stops with the last good state (before 2026-12-16 that step went through with an
    incomplete list)."""
    s = _solver(device)
    s.step()
    i = int(np.flatnonzero(s.particles.kind == FLUID)[50])
    _set_particle(s, "v", i, [0.0, 10.0, 0.0])
    with pytest.raises(SimulationError, match="two particles moved the neighbour skin .* between them within one step"):
        s.step()
    assert s.retaken_steps == 1 and s.step_count == 1


def test_runaway_velocity_stops_before_the_step(device):
    s = _solver(device)
    s.step()
    s.clock.max_speed = 10.0  # as the health check of a step would have measured it
    with pytest.raises(SimulationError, match="runaway velocity: max \\|v\\| = .* more than half the neighbour skin"):
        s.step()


def test_particle_out_of_the_domain_is_named(device):
    s = _solver(device)
    s.step()
    i = int(np.flatnonzero(s.particles.kind == FLUID)[7])
    _set_particle(s, "x", i, [50.0, 0.2, 0.0])
    with pytest.raises(SimulationError, match=f"particle {i}, left the domain, at x = \\(50"):
        s.step()


def test_body_reaching_the_bottom_stops_the_run(device):
    """Contact between a body and a wall is not modelled: a heavy body sinking onto the bottom stops the run."""
    case = load_case(os.path.join(CASES, "static_heel.toml"),
                     ["body[0].angle=0", "body[0].center=[0.5,0.075]", "body[0].heave=free", "body[0].mass=300.0",
                      "body[0].inertia=0.0", "time.end=0.5", "output.vtk=false"])
    s = Solver(case, device)
    with pytest.raises(SimulationError, match="body box reached the tank's bottom"):
        while s.time < case.time.end - 1e-9:
            s.step()


def test_sway_adds_the_frame_acceleration():
    case = load_case(os.path.join(CASES, "extreme", "sloshing_resonant.toml"))
    s = Solver(case, "cpu")
    omega = 2 * math.pi / 1.082
    g = s.frame.gravity(0.2)
    assert g[0] == pytest.approx(0.01 * omega**2 * math.sin(omega * 0.2), rel=1e-6)
    assert g[1] == pytest.approx(-9.81, rel=1e-6)


def test_time_step_above_the_gravity_number_is_refused():
    """dt = 2 ms passes the Courant check of hydrostatic.toml but blew up at step 18 (docs/extreme.md)."""
    from mps_warp.errors import CaseError

    with pytest.raises(CaseError, match="above the gravity-number limit"):
        _solver("cpu", ["time.dt=0.002"])


def test_health_check_counts_and_maximum_against_numpy(device):
    """The health kernel (a strided share of the particles per thread, one atomic per thread) on 10,000 particles,
    more than HEALTH_THREADS, with non-finite, escaped, dummy and surface particles: the counts and the largest fluid
    speed equal numpy's."""
    from mps_warp.kernels import integration as ik
    from mps_warp.kernels.codes import DUMMY, FLUID
    from mps_warp.physics.solver import HEALTH_THREADS

    rng = np.random.default_rng(5)
    n = 10_000
    assert n > HEALTH_THREADS
    x = rng.uniform(0.0, 1.0, size=(n, 3)).astype(np.float32)
    x[:, 2] = 0.0
    v = rng.normal(size=(n, 3)).astype(np.float32)
    kind = rng.choice([FLUID, 1, DUMMY], size=n, p=[0.8, 0.1, 0.1]).astype(np.int32)
    surface = (rng.random(n) < 0.2).astype(np.int32)
    x[rng.choice(n, 7, replace=False), 0] = 1.5  # escaped
    v[rng.choice(n, 5, replace=False), 1] = np.nan  # non-finite
    lower, upper = wp.vec3(0.0, 0.0, 0.0), wp.vec3(1.0, 1.0, 0.0)
    s2 = np.sum(v.astype(np.float64) ** 2, axis=1)
    counted = kind != DUMMY
    ok_ = np.isfinite(s2) & np.isfinite(x).all(axis=1) & (x[:, 0] <= 1.0) & (x[:, 1] <= 1.0)
    fluid = counted & ok_ & (kind == FLUID)
    speed2, counts = wp.zeros(1, dtype=float, device=device), wp.zeros(2, dtype=wp.int32, device=device)
    threads = min(n, HEALTH_THREADS)
    arrays = [wp.array(a, dtype=t, device=device) for a, t in ((x, wp.vec3), (v, wp.vec3), (kind, wp.int32),
                                                                (surface, wp.int32))]
    wp.launch(ik.health, dim=threads, device=device, inputs=[*arrays, lower, upper, threads], outputs=[speed2, counts])
    assert counts.numpy().tolist() == [int((counted & ~ok_).sum()), int((fluid & (surface == 1)).sum())]
    assert speed2.numpy()[0] == pytest.approx(np.max(np.sum(v[fluid].astype(np.float64) ** 2, axis=1)), rel=1e-6)
