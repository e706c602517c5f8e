"""Signal tools for the reports: least-squares harmonics, zero up-crossings, running means, phase averages.
Pure numpy, on (t, y) samples."""

from __future__ import annotations

import math

import numpy as np


def spectral_period(t: np.ndarray, eta: np.ndarray, omega: float) -> float:
    """The period whose least-squares harmonic is largest, scanned over 0.5-2 times omega (robust where noise
    adds false zero crossings)."""
    omegas = omega * np.linspace(0.5, 2.0, 301)
    amplitudes = [abs(harmonic(t, eta, w)) for w in omegas]
    return float(2 * math.pi / omegas[int(np.argmax(amplitudes))])


def zero_upcrossings(t: np.ndarray, eta: np.ndarray) -> np.ndarray:
    """Times where eta crosses zero upwards (linear interpolation)."""
    s = np.flatnonzero((eta[:-1] < 0) & (eta[1:] >= 0))
    return t[s] - eta[s] * (t[s + 1] - t[s]) / (eta[s + 1] - eta[s])


def harmonic(t: np.ndarray, eta: np.ndarray, omega: float) -> complex:
    """Least-squares first harmonic: eta ~ Re(A e^{-i omega t}) + c; returns A."""
    basis = np.stack([np.cos(omega * t), np.sin(omega * t), np.ones_like(t)], axis=1)
    (a, b, _), *_ = np.linalg.lstsq(basis, eta, rcond=None)
    return complex(a, b)  # Re((a + ib) e^{-i w t}) = a cos + b sin


def smooth(t: np.ndarray, eta: np.ndarray, width: float) -> np.ndarray:
    """Running mean over `width` seconds (a sinusoid of period T loses sinc(width/T): 0.4 % at T/20)."""
    dt = float(np.median(np.diff(t)))
    n = max(1, int(round(width / dt)))
    if n == 1:
        return eta
    kernel = np.ones(n) / n
    return np.convolve(np.pad(eta, (n // 2, n - 1 - n // 2), mode="edge"), kernel, mode="valid")


def dominant_omega(t: np.ndarray, y: np.ndarray) -> float:
    """The angular frequency of the largest least-squares harmonic over 0.2-5 Hz."""
    freqs = np.linspace(0.2, 5.0, 481)
    y = y - np.mean(y)
    amps = [abs(harmonic(t, y, 2 * math.pi * f)) for f in freqs]
    return 2 * math.pi * float(freqs[int(np.argmax(amps))])


def phase_average(t: np.ndarray, values: np.ndarray, period: float, window: tuple[float, float], bins: int = 40):
    """values averaged at the same phase over the whole periods in window: (phase times, mean, periods, t0)."""
    periods = int((window[1] - window[0]) // period)
    if periods < 1:
        return None
    t0 = window[1] - periods * period
    sel = (t >= t0) & (t < window[1])
    phase = ((t[sel] - t0) % period) / period
    index = np.minimum((phase * bins).astype(int), bins - 1)
    mean = np.array([values[sel][index == k].mean() if np.any(index == k) else np.nan for k in range(bins)])
    return (np.arange(bins) + 0.5) / bins * period, mean, periods, t0
