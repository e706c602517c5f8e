"""Floating bodies: geometry and mass properties, the rigid-motion integrator, hydrostatics of a heeled box."""

import math
import os

import warnings

import numpy as np
import pytest

from support import CASES, integrate
from mps_warp.analysis.validation import hydrostatic_heel_moment
from mps_warp.physics.bodies import RigidBody
from mps_warp.scene.polygons import polygon_moments
from mps_warp.case import load_case
from mps_warp.errors import CaseError
from mps_warp.scene.particles import FLUID, build_particles
from mps_warp.physics.solver import Solver

HEEL = os.path.join(CASES, "static_heel.toml")


def test_polygon_moments_of_a_box_and_a_triangle():
    box = np.array([[1.0, 2.0], [1.3, 2.0], [1.3, 2.1], [1.0, 2.1]])
    area, c, polar = polygon_moments(box)
    assert area == pytest.approx(0.03) and c == pytest.approx([1.15, 2.05])
    assert polar == pytest.approx(0.03 * (0.3**2 + 0.1**2) / 12)
    area, c, polar = polygon_moments(box[::-1])  # clockwise gives the same
    assert area == pytest.approx(0.03) and polar == pytest.approx(0.03 * (0.3**2 + 0.1**2) / 12)
    tri = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 3.0]])
    area, c, _ = polygon_moments(tri)
    assert area == pytest.approx(4.5) and c == pytest.approx([1.0, 1.0])


def test_heel_moment_is_the_wall_sided_formula():
    """Buoyancy moment of the half-immersed box turned about a cog on the waterline: GZ = sin(t) (GM + BM/2 tan^2 t)
    (wall-sided, exact while neither the deck nor the keel crosses the water)."""
    b, d, kg = 0.3, 0.05, 0.05
    box = np.array([[-b / 2, -d], [b / 2, -d], [b / 2, d], [-b / 2, d]])
    rho, g = 1000.0, 9.8
    volume = b * d
    bm = b**2 / (12 * d)
    gm = d / 2 + bm - kg
    for deg in (2.0, 10.0, 15.0):
        t = math.radians(deg)
        force, moment = hydrostatic_heel_moment(box, (0.0, 0.0), t, 0.0, rho, g)
        assert force == pytest.approx(rho * g * volume)
        assert moment == pytest.approx(-rho * g * volume * math.sin(t) * (gm + 0.5 * bm * math.tan(t) ** 2), rel=1e-9)


def _free_body(inertia=2.0):
    case = load_case(HEEL, ["body[0].roll=free", "body[0].angle=0"])
    p = build_particles(case)
    body = RigidBody(p.bodies[0], p.body_index[0], case.physics.gravity, "cpu")
    body.inertia = inertia
    return body


def test_leapfrog_against_the_analytic_oscillator():
    """I theta'' = -k theta from theta0 = 0.1 rad at rest: period 2 pi sqrt(I/k) and energy kept (second order)."""
    k, inertia = 50.0, 2.0
    exact = 2 * math.pi * math.sqrt(inertia / k)
    errors = []
    for n in (50, 100):
        body = _free_body(inertia)
        body.q[2] = body.q0[2] = 0.1
        rows = integrate(body, lambda a: -k * a, exact / n, 10 * n)
        t, angle, omega = rows.T
        down = np.flatnonzero((angle[:-1] > 0) & (angle[1:] <= 0))
        crossings = t[down] - angle[down] * (t[down + 1] - t[down]) / (angle[down + 1] - angle[down])
        period = float(np.mean(np.diff(crossings)))
        errors.append(abs(period / exact - 1))
        energy = 0.5 * inertia * omega**2 + 0.5 * k * angle**2
        assert np.ptp(energy) / energy[0] < 40.0 / n**2  # bounded, shrinks as dt^2
        assert abs(angle).max() == pytest.approx(0.1, rel=5.0 / n**2)
    assert errors[0] < 2e-3 and errors[1] < errors[0] / 3  # second order


def test_fixed_and_prescribed_degrees_of_freedom():
    body = _free_body()
    body.modes = ("prescribed", "fixed", "prescribed")
    body.amplitude = np.array([0.02, 0.0, math.radians(5.0)])
    body.period = 0.5
    rows = integrate(body, lambda a: 1.0e3, 0.001, 250)
    t = rows[:, 0]
    assert body.q[1] == body.q0[1]
    assert rows[:, 1] == pytest.approx(math.radians(5.0) * np.sin(2 * np.pi * t / 0.5), abs=1e-12)
    assert body.q[0] == pytest.approx(body.q0[0] + 0.02 * math.sin(2 * math.pi * t[-1] / 0.5))


def test_body_geometry_clears_the_water_and_checks_the_tank():
    case = load_case(HEEL, ["body[0].angle=0"])
    p = build_particles(case)
    b = p.bodies[0]
    assert b.mass == 15.0 and b.inertia == 0.262 and b.cog == pytest.approx([0.5, 0.3])
    fluid = p.x[p.kind == FLUID, :2]
    body = p.x[p.body_index[0], :2]
    gap = np.min(np.linalg.norm(fluid[:, None, :] - body[None, ::7, :], axis=2))
    assert gap > 0.49 * case.spacing  # no water inside the body or closer than half a spacing
    inside = (np.abs(fluid[:, 0] - 0.5) < 0.14) & (np.abs(fluid[:, 1] - 0.3) < 0.04)
    assert not inside.any()
    with pytest.raises(CaseError, match="outside the tank"):
        build_particles(load_case(HEEL, ["body[0].center=[0.1,0.3]"]))
    with pytest.raises(CaseError, match="mass"):
        build_particles(load_case(HEEL, ["body[0].mass=0.0"]))
    with pytest.raises(CaseError, match="whole multiple"):
        build_particles(load_case(HEEL, ["body[0].width=0.305"]))
    # a body larger than the tank is refused before its particles are laid out (the property test found
    # body[0].width = 4.6e15 m asking numpy for 92 GiB)
    fit = r"body\[0\] is 4\.939e\+07 m x 0\.1 m: it cannot fit in the tank, 1 m x 0\.5 m"
    with pytest.raises(CaseError, match=fit):
        build_particles(load_case(HEEL, ["body[0].width=49392124.0"]))


def _mean_over_last_half(case, device):
    s = Solver(case, device)
    rows = []
    while s.time < case.time.end - 1e-9:
        rows.append(s.step().bodies[0])
    rows = np.array(rows)
    return s, rows, rows[len(rows) // 2:].mean(axis=0)


# The hull integral of a hydrostatic pressure (CPU, 2026-12-18): force error below 1e-5 at every angle, moment
# error -0.02 / -0.29 / -0.11 / -0.00 / +1.9 % at 1 / 2 / 10 / 15 / 20 deg (at 20 deg the deck's corner is under the
# water); bounds about twice that.
HULL_BOUNDS = {0.0: 0.0, 1.0: 0.005, 2.0: 0.006, 10.0: 0.005, 15.0: 0.005, 20.0: 0.04}  # angle: moment, relative


@pytest.mark.parametrize("angle", [0.0, 1.0, 2.0, 10.0, 15.0, 20.0])
@pytest.mark.parametrize("clockwise", [False, True])
def test_hull_integral_of_hydrostatic_pressure(angle, clockwise):
    """[[body]].pressure_force = 'hull' (kernels/body.py hull_force_on_body) on the hull particles' pressure set to
    rho g (h - y), no fluid step: the buoyancy and moment of hydrostatics (mps_warp/analysis/validation.py), the
    outline given as a polygon either way round (HULL_BOUNDS)."""
    box = [[0.35, 0.25], [0.65, 0.25], [0.65, 0.35], [0.35, 0.35]]
    if clockwise:
        box = box[::-1]
    case = load_case(HEEL, [f"body[0].angle={angle}", "body[0].shape=polygon", f"body[0].polygon={box}",
                            "body[0].cog=[0.5,0.3]"])
    s = Solver(case, "cpu")
    b = s.bodies[0]
    assert b.pressure_force == "hull"
    rho, g, level = case.physics.density, 9.8, 0.3
    p = s.state.p.numpy()
    index = b.index.numpy()
    p[index] = np.maximum(rho * g * (level - s.state.x.numpy()[index, 1]), 0.0)
    s.state.p.assign(p)
    dt = case.time.dt
    s._prepare(dt)  # the host's part of the step: the bodies' poses and the frame's gravity, uploaded
    s.upload.upload()
    s.bodies.forces(dt)
    force = b.particle_force.numpy().astype(np.float64).sum(axis=0)
    moment = b.particle_torque.numpy().astype(np.float64).sum(axis=0)[0]
    exact_force, exact_moment = hydrostatic_heel_moment(b.geometry.polygon, b.geometry.cog, b.geometry.angle, level,
                                                        rho, g)
    print(f"\nhull integral {angle:g} deg: force {force[1]:.4f} ({force[1] / exact_force - 1:+.5%}), x {force[0]:+.2e},"
          f" moment {moment:+.5f} ({(moment / exact_moment - 1) if exact_moment else moment:+.5%})")
    assert force[1] == pytest.approx(exact_force, rel=1e-4)
    assert abs(force[0]) < 1e-4 * exact_force
    if angle == 0.0:
        assert abs(moment) < 1e-5
    else:
        assert moment == pytest.approx(exact_moment, rel=HULL_BOUNDS[angle])


def _heel(angle: float, device, overrides=(), start: float = 0.5):
    """The static heel as shipped at `angle`: the mean buoyancy and moment from `start` to the end (2 s unless an
    override says otherwise), the moment's std over that interval, and hydrostatics."""
    case = load_case(HEEL, [f"body[0].angle={angle}", *overrides])
    s = Solver(case, device)
    rows = []
    while s.time < case.time.end - 1e-9:
        info = s.step()
        rows.append((info.time, *info.bodies[0]))
    rows = np.array(rows)
    held = rows[rows[:, 0] > start + 1e-9]
    g = s.bodies[0].geometry
    force, moment = hydrostatic_heel_moment(g.polygon, g.cog, g.angle, 0.3, 1000.0, 9.8)
    assert np.all(rows[:, 3] == rows[0, 3])  # held
    return held[:, 8].mean(), held[:, 10].mean(), held[:, 10].std(), force, moment


# The static heel as shipped (cases/static_heel.toml: the scheme of cases/rolling_box.toml with the hull's pressure
# integral; l0 = 0.01 m, draft 5 spacings), CPU, one thread, 2026-12-18 (docs/bodies.md):
#   1 deg, 2 s from 0.5 s: moment -0.51 % (ppe.tolerance 5e-7 / 2e-6: -0.47 / -0.31 %; the windows 0.5-1.5 s and 1-2 s
#               of the same run -1.50 / +1.25 %: the tank's sloshing modulates the 1 deg moment by about 0.01 N m/m,
#               so a short run is not enough here: 0.5-1 s gave -4.0 %, 0.3-0.8 s -3.5 %), std 0.016 N m/m
#   2 deg, 0.8 s from 0.3 s: -0.12 % (0.5-2 s: +0.28 %, the tolerances +0.31 / +0.33 %; 0.5-1 s +0.72 %), std 0.008
#   10 deg, 0.8 s from 0.3 s: +0.18 % (0.5-2 s: +0.95 %), std 0.068 (0.5-2 s: 0.081; single-step spikes at the
#               raised bottom corner)
#   buoyancy 0.841-0.880 of hydrostatics at 0-20 deg over these windows (the free surface's P = 0 on its particles'
#   centres, half a spacing below the water's top, takes rho g l0 / 2 off the hull's pressure: 10 % at 5 spacings
#   of draft)
# Bounds: the moment within 3 % (the goal; the largest error with the spreads above stays under 2.3 %), the
# buoyancy within 0.80-0.93 of hydrostatics (the measured band widened by 0.04-0.05 each way), the std below 5 % of
# the 10 deg moment (0.16 N m/m; measured at most 0.081).
HEEL_RUNS = {1.0: (2.0, 0.5), 2.0: (0.8, 0.3), 10.0: (0.8, 0.3)}  # angle [deg]: (time.end, start of the mean) [s]


@pytest.mark.slow
@pytest.mark.parametrize("angle", list(HEEL_RUNS))
def test_static_heel_restoring_moment(device, angle):
    """The box held at a small and a moderate heel in still water: the fluid's moment about the cog against
    hydrostatics (measured errors and the bounds' reasons above)."""
    end, start = HEEL_RUNS[angle]
    buoyancy, moment, std, exact_force, exact_moment = _heel(angle, device, [f"time.end={end}"], start)
    print(f"\nstatic heel {angle:g} deg on {device}: buoyancy {buoyancy:.2f} N/m (hydrostatics {exact_force:.2f}), "
          f"moment {moment:.4f} N m/m (hydrostatics {exact_moment:.4f}, {(moment / exact_moment - 1) * 100:+.2f} %), "
          f"std {std:.4f}")
    assert moment == pytest.approx(exact_moment, rel=0.03)
    assert 0.80 < buoyancy / exact_force < 0.93
    _, moment_10 = hydrostatic_heel_moment(np.array([[0.35, 0.25], [0.65, 0.25], [0.65, 0.35], [0.35, 0.35]]),
                                           (0.5, 0.3), math.radians(10.0), 0.3, 1000.0, 9.8)
    assert std < 0.05 * abs(moment_10)


@pytest.mark.slow
def test_upright_box_has_no_moment(device):
    """The upright box held in still water as shipped, 0.6 s from 0.3 s: its moment is zero by symmetry. Measured
    (CPU): -0.0009 N m/m, std 0.0021 (over 0.5-2 s: +0.0003, 0.0024); the symmetric gradient (5), the case until
    2026-12-18, wandered from -0.09 to +0.24 N m/m (0.1 s means). Bound: 0.02 N m/m, the goal."""
    _, moment, std, _, _ = _heel(0.0, device, ["time.end=0.6"], 0.3)
    print(f"\nupright box on {device}: moment {moment:+.5f} N m/m, std {std:.5f}")
    assert abs(moment) < 0.02
    assert std < 0.02


@pytest.mark.slow
def test_upright_neutral_box_stays_put(device):
    """Neutrally buoyant (15 kg/m, draft 0.05 m), symmetric and upright, free in surge, heave and roll."""
    case = load_case(HEEL, ["body[0].angle=0", "body[0].roll=free", "body[0].heave=free", "body[0].surge=free",
                            "time.end=0.4"])
    s, rows, _ = _mean_over_last_half(case, device)
    l0 = case.spacing
    print(f"\nupright box on {device}: max |angle| {np.degrees(np.abs(rows[:, 2]).max()):.3f} deg, drift "
          f"x {np.abs(rows[:, 0] - 0.5).max() / l0:.3f} l0, y {np.abs(rows[:, 1] - 0.3).max() / l0:.3f} l0")
    # As shipped (the difference scheme, the hull's pressure integral), measured on the CPU: 0.016 deg of roll and
    # 0.007 l0 of surge in 0.4 s from particle noise (the symmetric gradient, the case until 2026-12-18: 0.009 deg,
    # 0.008 l0); bounds 0.5 deg and 0.25 l0 as before. Heave is not noise: the hull's pressure is rho g l0 / 2
    # short of the depth's (the free surface's P = 0 on its particles' centres, docs/bodies.md), the held upright box
    # carries 128.9 N/m of its 147 N/m, so the free box settles 18.1 / (rho g b) = 0.62 l0 deeper, starting from rest
    # at the wrong draft: measured at most 0.98 l0 below the start in 0.4 s (the symmetric gradient: 0.075 l0).
    # Bound 1.5 l0: the swing about that equilibrium, 2 x 0.62 l0 undamped, plus noise.
    assert np.degrees(np.abs(rows[:, 2]).max()) < 0.5
    assert np.abs(rows[:, 0] - 0.5).max() < 0.25 * l0
    assert np.abs(rows[:, 1] - 0.3).max() < 1.5 * l0


def test_decay_figures_of_a_damped_sinusoid():
    from mps_warp.analysis.body_report import decay_figures

    t = np.linspace(0.0, 5.0, 5001)
    period, decrement, level = 0.9, 0.3, 0.01
    omega = 2 * np.pi / period
    angle = 0.26 * np.exp(-decrement / period * t) * np.cos(omega * t) + level
    d = decay_figures(t, angle)
    assert d.period == pytest.approx(period, rel=2e-3)
    assert d.decrement == pytest.approx(decrement, rel=2e-3)
    assert d.mean == pytest.approx(level, abs=1e-6)


DECAY = {}
# The case as shipped (eq. (5)), and the scheme of the paper-scale body cases since 2026-12-16 (the difference
# gradient with the corrective matrix, shifting, collisions from 0.8 l0).
DECAY_SCHEMES = {"eq5": [],
                 "difference": ["mps.gradient=difference", "mps.gradient_correction=all", "shifting.enabled=true",
                                "shifting.coefficient=10", "shifting.minimum_speed=0.1", "collision.distance=0.8"]}
# Damped period [s] and logarithmic decrement: the round-off spreads below, widened by about 5 % and 20 %; and
# the largest swing after 1 s over the release.
DECAY_BANDS = {"eq5": ((0.79, 0.87), (1.2, 1.85)), "difference": ((0.86, 0.965), (0.09, 0.25))}
DECAY_SWING = {"eq5": 0.5, "difference": 0.9}


@pytest.mark.slow
@pytest.mark.parametrize("scheme", list(DECAY_SCHEMES))
def test_roll_decay_at_a_coarse_spacing(device, scheme):
    """cases/roll_decay_coarse.toml (l0 = 0.02 m, draft 2.5 spacings, 2 s, one radius of 3.1 l0): the angle decays
    with a finite period, the same on every device. Hydrostatics alone (no added inertia) gives
    2 pi sqrt(I / (rho g V GM)) = 0.75 s; added inertia lengthens it (0.89 s at the paper's spacing, H100).
    Eq. (5), measured on the CPU: period 0.828 s, log decrement 1.50, settling at -0.4 deg. Tolerances across
    devices: five CPU runs whose only difference is round-off-sized (ppe.tolerance 5e-7 to 2e-6) spread over
    0.828-0.834 s and 1.49-1.54; the bounds (5 %, 20 %) are several times that. With the former two radii
    (2.1 / 4.0 l0) the same five runs spread from 0.91 to 1.19 s: that case was chaotic, and its CUDA half failed on
    the H100. The difference scheme with the hull's pressure integral (its 'auto' body force since 2026-12-18; CPU,
    ppe.tolerance 5e-7, 7e-7, 1e-6, 2e-6): 0.9055-0.9190 s, 0.122-0.205, the swing after 1 s at most 0.69-0.78 of
    the release (with eq. (5)'s pair sum for the body, as until then: 0.8925-0.9020 s, 0.549-0.596, 0.36-0.38: the pair
    sum put 3.5 times the hull's damping on the body, damping the fluid does not feel, docs/bodies.md); its CUDA half
    has not yet run on a GPU."""
    from mps_warp.analysis.body_report import decay_figures

    case = load_case(os.path.join(CASES, "roll_decay_coarse.toml"), DECAY_SCHEMES[scheme])
    s = Solver(case, device)
    rows = []
    while s.time < case.time.end - 1e-9:
        info = s.step()
        rows.append((info.time, info.bodies[0][2]))
    t, angle = np.array(rows).T
    d = decay_figures(t, angle)
    print(f"\nroll decay ({scheme}) on {device}: {d.text()}")
    first = abs(angle[0] - d.mean)
    assert np.all(np.abs(angle[t > 1.0] - d.mean) < DECAY_SWING[scheme] * first)  # it decays
    (t_low, t_high), (d_low, d_high) = DECAY_BANDS[scheme]
    assert t_low < d.period < t_high and d_low < d.decrement < d_high
    DECAY[scheme, device] = d
    cpu = DECAY.get((scheme, "cpu"))
    if device != "cpu" and cpu is None:
        warnings.warn(f"the CPU run of this test ({scheme}) was not selected: CPU-vs-{device} comparison NOT made")
    if device != "cpu" and cpu is not None:  # repeatable across devices
        assert d.period == pytest.approx(cpu.period, rel=0.05)
        assert d.decrement == pytest.approx(cpu.decrement, rel=0.2)


def test_decay_figures_ignore_the_noise_after_the_decay():
    """A strongly damped sinusoid that has decayed below 5 % of the release, then 1-degree wiggles of another
    period (what the paper-scale decay on the H100 showed after 4 s): the figures come from the decay alone."""
    from mps_warp.analysis.body_report import decay_figures

    t = np.linspace(0.0, 5.0, 5001)
    period, decrement = 0.9, 1.2
    omega = 2 * np.pi / period
    angle = np.radians(15.0) * np.exp(-decrement / period * t) * np.cos(omega * t)
    angle += np.radians(1.0) * np.sin(2 * np.pi * (t - 2.5) / 0.8) * (t > 2.5)
    d = decay_figures(t, angle)
    assert d.period == pytest.approx(period, rel=0.02)
    assert d.decrement == pytest.approx(decrement, rel=0.1)
    assert d.extrema[-1, 0] < 2.5



def test_decay_stops_when_the_radiated_waves_are_back():
    """cases/roll_decay.toml (the box's sides 1.35 m from the 3 m tank's end walls, 0.9 m of water): its radiated
    waves are back after 2 x 1.35 m at linear theory's group velocity (0.725 m/s in deep water at 0.93 s); a decay
    whose swing grows again after that (as the paper-scale run's did after 3.3 s, H200) gives the figures of its
    part before."""
    from mps_warp.analysis.body_report import decay_figures, decay_in_tank, radiation_return

    case = load_case(os.path.join(CASES, "roll_decay.toml"))
    back = radiation_return(case, "box", 0.93)
    assert back.distance == pytest.approx(2.7) and back.reflector == "end wall"
    assert back.speed == pytest.approx(9.8 / (2 * 2 * np.pi / 0.93), rel=0.01)  # deep water: g / (2 omega)
    t = np.linspace(0.0, 5.0, 12501)
    period, decrement = 0.93, 0.35
    omega = 2 * np.pi / period
    angle = np.radians(15.0) * np.exp(-decrement / period * t) * np.cos(omega * t)
    late = t > back.time
    angle[late] += np.radians(3.0) * (t[late] - back.time) * np.sin(2 * np.pi * (t[late] - back.time) / 1.0)
    d, seen = decay_in_tank(t, angle, case, "box")
    assert seen is not None and seen.time == pytest.approx(back.time, rel=0.05)
    assert d.extrema[-1, 0] <= seen.time
    assert d.period == pytest.approx(period, rel=5e-3) and d.decrement == pytest.approx(decrement, rel=0.03)
    whole = decay_figures(t, angle)
    assert whole.period > 1.02 * period  # the whole run's figures carry the tank's waves
    d, seen = decay_in_tank(t[t < 3.0], angle[t < 3.0], case, "box")  # a run that ends before they are back
    assert seen is None and d.period == pytest.approx(period, rel=5e-3)


def test_radiated_waves_come_back_from_the_nearest_reflector(tmp_path):
    """The return's reflector: an unnamed body is body0 as in its results; a beach's toe counts only beyond the body;
    a second body nearer than the walls is the reflector; a return before two turning points gives NaN figures."""
    from mps_warp import override
    from mps_warp.analysis.body_report import decay_in_tank, radiation_return

    base = load_case(os.path.join(CASES, "roll_decay.toml"))
    assert radiation_return(override(base, {"body[0].name": ""}), "body0", 0.93).distance == pytest.approx(2.7)
    beyond = override(base, {"beach.enabled": True, "beach.toe": 2.2})
    assert radiation_return(beyond, "box", 0.93).reflector == "beach toe"
    assert radiation_return(beyond, "box", 0.93).distance == pytest.approx(2 * (2.2 - 1.65))
    behind = override(base, {"beach.enabled": True, "beach.toe": 1.0})  # under the box: not a reflector ahead of it
    assert radiation_return(behind, "box", 0.93).reflector == "end wall"
    text = open(os.path.join(CASES, "roll_decay.toml")).read()
    (tmp_path / "two.toml").write_text(text + '\n[[body]]\nname = "other"\nshape = "box"\ncenter = [2.5, 0.9]\n'
                                       'width = 0.3\nheight = 0.1\nmass = 15.0\ninertia = 0.262\ncog = [2.5, 0.9]\n')
    second = load_case(str(tmp_path / "two.toml"), ["tank.width=6.0", "fluid[0].x=[0.0,6.0]"])
    back = radiation_return(second, "box", 0.93)
    assert back.reflector == "body other" and back.distance == pytest.approx(2 * (2.35 - 1.65))
    t = np.linspace(0.0, 5.0, 12501)
    angle = np.radians(15.0) * np.exp(-0.35 / 0.93 * t) * np.cos(2 * np.pi / 0.93 * t)
    near = override(base, {"tank.width": 1.8, "fluid[0].x": [0.0, 1.8], "body[0].center": [0.9, 0.9],
                           "body[0].cog": [0.9, 0.9]})  # 0.75 m from each wall: back after 2.1 s
    d, seen = decay_in_tank(t, angle, near, "box")
    assert seen is not None and seen.time == pytest.approx(2 * 0.75 / 0.73, rel=0.05) and np.isfinite(d.period)
    wall = override(base, {"tank.width": 0.34, "fluid[0].x": [0.0, 0.34], "body[0].center": [0.17, 0.9],
                           "body[0].cog": [0.17, 0.9]})  # 2 cm from each wall: back before a turning point
    d, seen = decay_in_tank(t, angle, wall, "box")
    assert seen is not None and seen.time < 0.1 and not np.isfinite(d.period)

TWO_BODIES = """
[case]
name = "two_boxes"
[physics]
gravity = [0.0, -9.8]
viscosity = 1.01e-6
[particles]
spacing = 0.02
[time]
end = 0.1
dt = 0.001
velocity_scale = 0.5
[tank]
width = 2.0
height = 0.6
[[fluid]]
x = [0.0, 2.0]
y = [0.0, 0.3]
[[body]]
name = "port"
shape = "box"
center = [0.59, 0.29]  # faces on lattice lines (l0 = 0.02 m)
width = 0.3
height = 0.1
mass = 15.0
inertia = 0.262
angle = 10.0
surge = "fixed"
heave = "fixed"
roll = "fixed"
[[body]]
name = "starboard"
shape = "box"
center = [1.41, 0.29]  # the mirror image about x = 1 m
width = 0.3
height = 0.1
mass = 15.0
inertia = 0.262
angle = -10.0
surge = "fixed"
heave = "fixed"
roll = "fixed"
[output]
vtk = false
frame_interval = 0.05
"""


def test_two_bodies_in_one_tank_and_their_output(tmp_path):
    """Two boxes, mirror images about the tank's centre, held at +10 and -10 deg: each gets its own particles and its
    own bodies/<name>/ group in results.h5 with every field of docs/output.md, one value per step; they keep their
    poses, and their moments are mirror images (equal and opposite) and restoring once the pressure has built up.
    (Free and prescribed motions: test_fixed_and_prescribed_degrees_of_freedom and the decay test.)"""
    import h5py

    from mps_warp.cli import main
    from mps_warp.io.output import BODY_FIELDS

    path = tmp_path / "two.toml"
    path.write_text(TWO_BODIES)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-progress"]) == 0
    with h5py.File(out / "results.h5") as f:
        steps = f["steps/time"][:]
        assert set(f["bodies"]) == {"port", "starboard"}
        ranges = [tuple(f[f"bodies/{n}"].attrs["particles"]) for n in ("port", "starboard")]
        assert ranges[0][1] < ranges[1][0] or ranges[1][1] < ranges[0][0]  # separate particle sets
        for name in ("port", "starboard"):
            g = f[f"bodies/{name}"]
            for field in BODY_FIELDS:
                assert g[field].shape == steps.shape and np.isfinite(g[field][:]).all(), (name, field)
        port, star = f["bodies/port"], f["bodies/starboard"]
        assert port["angle"][:] == pytest.approx(math.radians(10.0), abs=1e-7)
        assert port["x"][:] == pytest.approx(0.59) and port["y"][:] == pytest.approx(0.29)
        assert star["angle"][:] == pytest.approx(math.radians(-10.0), abs=1e-7)
        late = steps > 0.05
        m_port, m_star = port["torque_pressure"][late].mean(), star["torque_pressure"][late].mean()
        print(f"\ntwo boxes: mean moments {m_port:.4f} and {m_star:.4f} N m/m")
        assert m_port == pytest.approx(-m_star, rel=0.05)
        assert m_port < 0  # restoring: a box heeled anticlockwise is turned back


def test_wall_layers_in_the_tank_and_the_body():
    """walls.wall_layers = 2: the two outer solid layers of the tank and of a body are WALL (in the PPE), the dummy
    layers behind them complete the supports (wall_layers + ceil(re) - 1 solid layers), every dummy's parent is a
    wall particle of its own group."""
    from mps_warp.scene.particles import DUMMY, WALL, dummy_layers, solid_layers

    one, two = (build_particles(load_case(HEEL, ["body[0].angle=0", f"walls.wall_layers={k}"])) for k in (1, 2))
    case = load_case(HEEL, ["walls.wall_layers=2"])
    assert solid_layers(case) == 2 + dummy_layers(case)
    l0 = case.spacing
    for p in (one, two):
        dummies = p.kind == DUMMY
        assert (p.kind[p.parent[dummies]] == WALL).all() and (p.group[p.parent[dummies]] == p.group[dummies]).all()
    # the tank's bottom: wall rows at y = -l0/2 (and -3 l0/2 with two layers), dummies below
    for p, rows in ((one, 1), (two, 2)):
        bottom = (p.x[:, 0] > 0.1) & (p.x[:, 0] < 0.2) & (p.x[:, 1] < 0)
        depth = np.round(-p.x[bottom, 1] / l0 - 0.5).astype(int)  # 0 for the first solid row
        assert (p.kind[bottom][depth < rows] == WALL).all() and (p.kind[bottom][depth >= rows] == DUMMY).all()
        assert depth.max() == rows + dummy_layers(case) - 1
    body1, body2 = (p.kind[p.body_index[0]] for p in (one, two))
    assert len(body2) >= len(body1) and (body2 == WALL).sum() > 1.8 * (body1 == WALL).sum()
