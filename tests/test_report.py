"""The gauge analysis against exact signals: heights, periods, phase, RMS error, the two-gauge reflection and the
incident and reflected waves from many gauges."""

import math

import numpy as np
import pytest

from mps_warp.analysis.report import (analyse_gauge, arrived_period, fitted_wavenumber, reflection, reflection_point,
                                      separate, zero_upcrossings)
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


def gauge_row(t, k, omega, amplitude, reflection, noise, seed):
    """Seven gauges 0.25 m apart from 1 m: an incident wave of the amplitude, a reflected one of `reflection` times
    it (both of wavenumber k), and Gaussian noise of that standard deviation."""
    rng = np.random.default_rng(seed)
    xs = 1.0 + 0.25 * np.arange(7)
    return xs, [amplitude * np.cos(k * x - omega * t + 0.4) + reflection * amplitude * np.cos(-k * x - omega * t + 1.9)
                + noise * rng.standard_normal(t.size) for x in xs]


def test_many_gauges_separate_incident_and_reflected_waves_of_another_length():
    """Seven gauges 0.25 m apart under an incident wave of 14 mm amplitude and a reflected one of 0.23 of it, both
    with a wavenumber 12 % under theory's and 1 mm of noise: with the wavenumber fitted the fit returns the heights
    within 1 % and the reflection within 0.01; with theory's wavenumber the incident height is 6 % low and the
    residual large (the test of the fit's use)."""
    t = np.arange(0, 20, 2e-3)
    k = 0.88 * WAVE.k
    xs, etas = gauge_row(t, k, WAVE.omega, 0.014, 0.23, 0.001, seed=3)
    fit = separate(t, etas, xs, WAVE, (2.0, 19.0), fit_k=True)
    assert fit.k == pytest.approx(k, rel=2e-3)
    assert fit.incident_height == pytest.approx(0.028, rel=0.01)
    assert fit.reflection == pytest.approx(0.23, abs=0.01)
    assert fit.residual < 0.02 and fit.gauges == 7
    fixed = separate(t, etas, xs, WAVE, (2.0, 19.0))
    assert fixed.residual > 10 * fit.residual
    assert fixed.incident_height < 0.97 * 0.028


def test_the_wavenumber_fit_does_not_take_the_gauges_alias():
    """Gauges 0.25 m apart under the 0.6 s wave (L = 0.56 m: 0.445 L apart, the row's Nyquist wavenumber pi / 0.25 is
    1.12 x theory's k). An incident wave of wavenumber k' reads at the gauges exactly as a reflected one of 2 pi / 0.25
    - k', 1.28 x theory's k, inside the fit's +-30 %: the fit must stay on k's side of pi / 0.25, or it swaps the
    incident and the reflected wave (the paper tank's 0.6 s member read -98.9 %)."""
    wave = PistonWave(height=0.0163, period=0.6, depth=0.9, ramp_periods=2.0)
    t = np.arange(0, 10, 2e-3)
    k = 0.964 * wave.k  # a wave 3.6 % long, as measured: its alias lies next to the search's grid
    xs, etas = gauge_row(t, k, wave.omega, 0.0075, 0.1, 0.0005, seed=5)
    fit = separate(t, etas, xs, wave, (2.0, 9.5), fit_k=True)
    assert fit.k == pytest.approx(k, rel=3e-3)
    assert fit.incident_height == pytest.approx(0.015, rel=0.01)
    assert fit.reflection == pytest.approx(0.1, abs=0.01)


def test_reflection_point_and_the_period_after_arrival():
    """The reflection point: where the slope's depth is half a wavelength, between the toe and the shoreline; the
    period over a record that a reflection of the same frequency joins is the paddle's within the phase the joining
    wave shifts (0.28 rad over 13 waves: 0.34 %)."""
    from types import SimpleNamespace

    case = SimpleNamespace(beach=SimpleNamespace(enabled=True, toe=3.0, slope=0.4))
    assert reflection_point(case, WAVE) == pytest.approx(3.0 + (0.9 - WAVE.length / 2) / 0.4)
    long = PistonWave(height=0.029, period=1.4, depth=0.9)
    assert long.length > 1.8 and reflection_point(case, long) == 3.0
    assert reflection_point(SimpleNamespace(beach=SimpleNamespace(enabled=False)), WAVE) == math.inf
    t = np.arange(0, 12, 1e-3)
    eta = 0.0145 * np.sin(WAVE.omega * t) + 0.004 * np.sin(WAVE.omega * t + 2.0) * (t > 6.0)
    assert arrived_period(t, eta, WAVE, 1.0) == pytest.approx(0.8, rel=5e-3)
    assert arrived_period(t, 0.0145 * np.sin(WAVE.omega * t), WAVE, 1.0) == pytest.approx(0.8, rel=1e-4)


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


def test_still_water_levels_are_judged_by_their_window_means():
    """Each gauge's mean, and the lowest and highest of its 1 s means, exactly for piecewise-constant levels; a
    fast oscillation averages out of the windows; a record shorter than a window is refused."""
    from mps_warp.analysis.report import still_levels
    from mps_warp.errors import CaseError

    t = np.linspace(0, 3, 3001)
    steps = np.where(t < 1, 0.0, np.where(t < 2, 2e-4, -1e-4))
    gauges = {"far": (2.0, steps), "near": (1.0, 1e-3 * np.sin(2 * np.pi * 10 * t))}
    near, far = still_levels(t, gauges)
    assert (near.name, far.name) == ("near", "far")
    assert far.mean == pytest.approx(1e-4 / 3, abs=1e-7)  # the mean of every sample
    assert (far.low, far.high, far.worst) == (pytest.approx(-1e-4), pytest.approx(2e-4), pytest.approx(2e-4))
    assert near.worst < 1e-9
    with pytest.raises(CaseError, match="windows of 1 s"):
        still_levels(t[t < 0.5], gauges)


def test_still_water_verdict_is_against_a_tenth_of_the_spacing():
    """The worst window mean, 0.2 mm here, is within 0.1 l0 at l0 = 4 mm and outside it at l0 = 1 mm."""
    from types import SimpleNamespace

    from mps_warp.analysis.report import still_water_report

    t = np.linspace(0, 2, 2001)
    gauges = {"g": (1.0, np.where(t < 1, 0.0, 2e-4))}
    for spacing, verdict in [(0.004, "within 0.1 l0"), (0.001, "OUTSIDE 0.1 l0")]:
        lines = []
        still_water_report(SimpleNamespace(particles=SimpleNamespace(spacing=spacing)), t, gauges, lines.append)
        assert lines[-1].endswith(f"at g: {verdict}"), lines


def test_report_of_still_water_reads_its_gauges_against_zero(tmp_path, monkeypatch):
    """`mps-warp report` on a run with the paddle at rest: every gauge's level and the verdict against 0.1 l0 (the
    short flume held still for 20 steps, judged over 5 ms windows), and a plot."""
    import os

    from support import CASES
    from mps_warp.analysis import report as rep
    from mps_warp.cli import main

    out = tmp_path / "still"
    assert main(["run", os.path.join(CASES, "wave_tank_short.toml"), "--out", str(out), "--no-progress",
                 "--set", "time.end=0.02", "--set", "output.vtk=false", "--set", 'wavemaker.kind="none"']) == 0
    monkeypatch.setattr(rep, "STILL_WINDOW", 0.005)
    lines = []
    assert rep.report(out, log=lines.append) == []
    assert sum("window means" in line for line in lines) == 2  # the case's two gauges
    verdict = [line for line in lines if line.strip().startswith("worst window mean")]
    assert len(verdict) == 1 and verdict[0].endswith("within 0.1 l0"), lines
    assert (out / "gauges.png").exists()
