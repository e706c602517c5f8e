"""Linear wave theory: dispersion relation and Biesel's piston transfer function against tabulated values."""

import math

import numpy as np
import pytest

from mps_warp.physics.waves import PistonWave, group_velocity, piston_transfer, wave_number

G = 9.81


@pytest.mark.parametrize("period,depth", [(0.8, 0.9), (2.0, 0.5), (10.0, 5.0), (1.0, 100.0), (20.0, 0.2)])
def test_dispersion_relation_is_solved(period, depth):
    omega = 2 * math.pi / period
    k = wave_number(omega, depth, G)
    assert G * k * math.tanh(k * depth) == pytest.approx(omega**2, rel=1e-12)


def test_dispersion_limits():
    omega = 2 * math.pi / 0.8
    assert wave_number(omega, 100.0, G) == pytest.approx(omega**2 / G, rel=1e-12)  # deep water
    k = wave_number(2 * math.pi / 60.0, 0.5, G)
    assert k == pytest.approx(2 * math.pi / 60.0 / math.sqrt(G * 0.5), rel=1e-3)  # shallow water


def test_paper_wave_numbers():
    # ../shared/reference/waves.md: h = 0.9 m, T = 0.8 s: k = 6.288 1/m, L = 0.9992 m, kh = 5.66,
    # H/S = 1.9994, S = 14.50 mm, c = 1.249 m/s, cg = 0.625 m/s
    w = PistonWave(height=0.029, period=0.8, depth=0.9, g=G)
    assert w.k == pytest.approx(6.288, abs=5e-4)
    assert w.length == pytest.approx(0.9992, abs=1e-4)
    assert piston_transfer(w.k * 0.9) == pytest.approx(1.9994, abs=1e-4)
    assert w.stroke == pytest.approx(0.01450, abs=1e-5)
    assert w.celerity == pytest.approx(1.249, abs=1e-3)
    assert w.group_velocity == pytest.approx(0.625, abs=1e-3)


def test_biesel_limits():
    assert piston_transfer(50.0) == pytest.approx(2.0, rel=1e-9)  # deep water: H = 2 S
    for kh in (1e-3, 1e-2):
        assert piston_transfer(kh) == pytest.approx(kh, rel=1e-3)  # shallow water: H/S = kh
    # intermediate depth, by hand: 2 (cosh 2 - 1) / (sinh 2 + 2) = 5.52439 / 5.62686
    assert piston_transfer(1.0) == pytest.approx(0.98179, abs=1e-5)
    assert piston_transfer(1000.0) == 2.0


def test_group_velocity_limits():
    k = 10.0
    assert group_velocity(k, 100.0, G) == pytest.approx(0.5 * math.sqrt(G / k), rel=1e-9)
    assert group_velocity(1e-3, 1.0, G) == pytest.approx(math.sqrt(G), rel=1e-5)


def test_paddle_kinematics_and_ramp():
    w = PistonWave(height=0.029, period=0.8, depth=0.9, g=G, ramp_periods=2.0)
    t = np.linspace(0, 4.0, 40001)
    x, u = w.position(t), w.velocity(t)
    assert x[0] == 0.0 and u[0] == 0.0
    # velocity is the derivative of position, ramp included
    np.testing.assert_allclose(np.gradient(x, t)[1:-1], u[1:-1], atol=1e-4 * w.stroke * w.omega)
    # after the ramp: the formula
    late = t >= 1.6
    np.testing.assert_allclose(x[late], 0.5 * w.stroke * np.sin(w.omega * t[late]), atol=1e-15)
    # during it, bounded by the ramp
    assert np.all(np.abs(x[t < 1.6]) <= 0.5 * w.stroke * (1 - np.cos(np.pi * t[t < 1.6] / 1.6)) / 2 + 1e-15)
    from_length = PistonWave.from_length(0.029, w.length, 0.9, g=G)
    assert from_length.period == pytest.approx(0.8, rel=1e-10)


@pytest.mark.parametrize("ramp_periods,phase", [(2.0, 0.0), (0.0, 0.3), (1.5, -1.0)])
def test_solver_paddle_is_the_wave_bit_for_bit(ramp_periods, phase):
    # the solver's scalar paddle (mps_warp/wavemaker.py, kept off the dispersion solve) must be PistonWave's X and dX/dt
    # exactly, before, inside and after the ramp, at the paper's step times and at the ramp's ends
    from mps_warp.physics.wavemaker import RegularMotion

    wave = PistonWave(0.029, 0.8, 0.9, G, ramp_periods, phase)
    motion = RegularMotion(wave)
    t = np.concatenate([np.linspace(-0.1, 4.0, 4001), np.arange(0, 5000) * 0.0004, [0.0, ramp_periods * 0.8]])
    position = np.array([motion.position(float(s)) for s in t])
    velocity = np.array([motion.velocity(float(s)) for s in t])
    np.testing.assert_array_equal(position, wave.position(t))
    np.testing.assert_array_equal(velocity, wave.velocity(t))
    assert np.abs(velocity).max() > 0.05  # the wave moves the paddle (0.5 S omega = 0.057 m/s)


def test_complete_linear_solution_far_field_volume_and_rest():
    """waves.piston_elevation, the complete linear solution of a ramped piston (the report's reference): far from the
    paddle and after the ramp it is the progressive wave; at every time the water it lifts is the volume the paddle
    has pushed in, h X(t) (exact for an incompressible fluid, evanescent modes included); far ahead of the front
    the water is at rest."""
    from mps_warp.physics.waves import piston_elevation

    wave = PistonWave(0.029, 0.8, 0.9)
    t = np.linspace(12.0, 14.0, 201)
    eta = piston_elevation(wave.position, [3.0], t, 0.9, omega_max=12 * wave.omega)[0]
    assert np.abs(eta - wave.elevation(3.0, t)).max() < 0.005 * 0.5 * wave.height  # measured 0.23 %
    # The volume: fine near the paddle, where the evanescent modes decay over h / (n pi); long waves (sqrt(g h) =
    # 3 m/s) have not reached 10 m by t = 2.3 s.
    x = np.concatenate([np.linspace(0.0, 0.1, 400, endpoint=False), np.linspace(0.1, 10.0, 2000)])
    for time in (1.0, 2.3):
        lifted = np.trapezoid(piston_elevation(wave.position, x, [time], 0.9, omega_max=12 * wave.omega)[:, 0], x)
        assert lifted == pytest.approx(0.9 * wave.position(time), rel=1e-3)  # measured 1e-5 and 2e-4; no evanescent modes: -58 %
    early = piston_elevation(wave.position, [20.0], np.linspace(0.0, 1.0, 11), 0.9, omega_max=12 * wave.omega)
    assert np.abs(early).max() < 1e-4 * wave.height
    with pytest.raises(ValueError):
        piston_elevation(wave.position, [-1.0], t, 0.9)
