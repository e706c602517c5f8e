"""The gauge analysis against exact signals: heights, periods, phase, RMS error and the two-gauge reflection."""

import math

import numpy as np
import pytest

from mps_warp.analysis.report import analyse_gauge, fitted_wavenumber, reflection, zero_upcrossings
from mps_warp.physics.waves import PistonWave

WAVE = PistonWave(height=0.029, period=0.8, depth=0.9, ramp_periods=2.0)


def test_exact_wave_gives_exact_figures():
    t = np.arange(0, 12, 4e-4)
    x = 1.0
    r = analyse_gauge(t, WAVE.elevation(x, t), x, WAVE, (4.0, 11.0))
    assert r.waves >= 7
    assert r.height == pytest.approx(0.029, rel=0.005)  # the T/20 smoothing costs 0.4 %
    assert r.period == pytest.approx(0.8, rel=1e-4)
    assert abs(r.phase_lag) < 0.01 and r.rms_error < 1e-9
    assert r.harmonic_height == pytest.approx(0.029, rel=1e-3)
    assert r.spectral_period == pytest.approx(0.8, rel=0.006)  # the scan's step is 0.5 % of the frequency


def test_spikes_bias_the_crossing_height_not_the_harmonic():
    """A gauge signal with spikes like a coarse run's particle noise (40 spikes of 5 ms, 10 mm up or down, on a
    17.4 mm wave). The zero-crossing height comes out 6 % high, the first harmonic within 2 %, and the spectral
    period exact to the scan's step."""
    t = np.arange(0, 12, 4e-4)
    x = 1.0
    eta = 0.6 * WAVE.elevation(x, t)
    rng = np.random.default_rng(3)
    for c in rng.uniform(4.0, 11.0, 40):  # 40 spikes of 5 ms
        eta[np.abs(t - c) < 0.0025] += rng.choice([-1, 1]) * 0.01
    r = analyse_gauge(t, eta, x, WAVE, (4.0, 11.0))
    assert r.height > 1.04 * 0.6 * 0.029
    assert r.harmonic_height == pytest.approx(0.6 * 0.029, rel=0.02)
    assert r.spectral_period == pytest.approx(0.8, rel=0.006)


def test_noise_delay_and_damping_are_measured():
    t = np.arange(0, 12, 4e-4)
    x = 1.0
    rng = np.random.default_rng(0)
    lag = 0.05  # s, 22.5 degrees
    eta = 0.8 * WAVE.elevation(x, t - lag) + rng.normal(0, 0.001, t.size)
    r = analyse_gauge(t, eta, x, WAVE, (4.0, 11.0))
    assert r.height == pytest.approx(0.8 * 0.029, rel=0.03)
    assert r.period == pytest.approx(0.8, rel=2e-3)
    assert r.phase_lag == pytest.approx(360 * lag / 0.8, abs=1.0)  # arrives later: a positive lag
    expected = math.sqrt(np.mean((eta - WAVE.elevation(x, t))[(t >= 4) & (t <= 11)] ** 2)) / (0.029 / 2)
    assert r.rms_error == pytest.approx(expected, rel=1e-9)


def test_zero_upcrossings():
    t = np.linspace(0, 2, 2001)
    up = zero_upcrossings(t, np.sin(2 * np.pi * t - 0.3))
    np.testing.assert_allclose(up, (0.3 / (2 * np.pi) + np.arange(2)), atol=1e-6)


def test_two_gauge_reflection():
    t = np.arange(0, 20, 1e-3)
    k, w = WAVE.k, WAVE.omega
    kr = 0.2
    def eta(x):
        return 0.01 * np.cos(k * x - w * t) + kr * 0.01 * np.cos(-k * x - w * t + 0.7)
    x1, x2 = 1.0, 1.0 + WAVE.length / 4
    assert reflection(t, eta(x1), eta(x2), x1, x2, WAVE, (2.0, 19.0)) == pytest.approx(kr, rel=1e-6)


def test_wavenumber_from_the_gauges_phases():
    """Eleven gauges of a wave 15 % longer than linear theory's at the same period (eta = H/2 cos(0.85 k x - w t)
    after the ramp, as the coarse tank showed): the phases' slope gives 0.85 k; with theory's own wave, k; fewer
    than three gauges give None."""
    t = np.arange(0, 12, 4e-4)
    xs = np.linspace(0.3, 2.1, 11)
    for factor in (0.85, 1.0):
        reports = []
        for x in xs:
            eta = 0.5 * WAVE.height * np.cos(factor * WAVE.k * x - WAVE.omega * t) * (t > 4.0)
            reports.append(analyse_gauge(t, eta, x, WAVE, (5.0, 11.0)))
        assert fitted_wavenumber(reports, WAVE) == pytest.approx(factor * WAVE.k, rel=1e-3)
    assert fitted_wavenumber(reports[:2], WAVE) is None
