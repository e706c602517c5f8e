"""Linear water waves and the piston wavemaker: dispersion relation, Biesel transfer function, paddle motion.

Formulas (Dean & Dalrymple; Biesel 1951):
  omega^2 = g k tanh(k h)                                  dispersion, solved for k (not approximated)
  H / S = 2 (cosh 2kh - 1) / (sinh 2kh + 2kh)              piston transfer function, S the full stroke
  X(t) = r(t) (S/2) sin(omega t)                           paddle position, r a ramp from 0 to 1
  eta(x, t) = (H/2) cos(k x - omega t)                     the progressive wave it makes (in phase with dX/dt)

`piston_elevation` gives the whole linear solution for any paddle motion from rest (the ramp's transient and the
evanescent near field included) in a tank without end, frequency by frequency:
  eta = Re[X0 (-i F0 e^{i k x} + sum_n Fn e^{-k_n x}) e^{-i omega t}]   for X = Re[X0 e^{-i omega t}]
  F0 = 2 (cosh 2kh - 1) / (sinh 2kh + 2kh),  Fn = 2 (1 - cos 2k_n h) / (sin 2k_n h + 2 k_n h),
  omega^2 = -g k_n tan(k_n h)  (the evanescent modes, k_n h in ((n - 1/2) pi, n pi))
(Dean & Dalrymple, Water Wave Mechanics, ch. 6: the modes' coefficients from the paddle's velocity profile).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq


def wave_number(omega: float, depth: float, g: float = 9.81) -> float:
    """k solving omega^2 = g k tanh(k h) (brentq on a bracket that always holds the root)."""
    if omega <= 0 or depth <= 0 or g <= 0:
        raise ValueError("omega, depth and g must be positive")
    low = max(omega**2 / g, omega / math.sqrt(g * depth))  # tanh(kh) <= 1 and tanh(kh) <= kh
    high = low
    f = lambda k: g * k * math.tanh(k * depth) - omega**2  # noqa: E731
    while f(high) < 0:
        high *= 2.0
    if f(low) >= 0:
        return low
    return brentq(f, low, high, xtol=1e-14, rtol=1e-14, maxiter=200)


def _bisect(f, low, high, iterations: int = 80):
    """Elementwise root of f on [low, high] (arrays; f(low) and f(high) of opposite signs)."""
    f_low = f(low)
    for _ in range(iterations):
        mid = 0.5 * (low + high)
        f_mid = f(mid)
        left = np.sign(f_mid) == np.sign(f_low)
        low, f_low = np.where(left, mid, low), np.where(left, f_mid, f_low)
        high = np.where(left, high, mid)
    return 0.5 * (low + high)


def piston_elevation(position, x, t, depth: float, g: float = 9.81, omega_max: float = 100.0, modes: int = 30,
                     pad: float = 200.0) -> np.ndarray:
    """Linear-theory elevation eta[i, j] at x[i] >= 0 and times t[j] >= 0 made by a piston at rest until t = 0 whose
    displacement is position(t) (vectorised), in water of depth h without end (no beach, no reflection).

    The motion is sampled up to max(t), ended by a half-cosine over 1 s, padded with `pad` seconds of rest (so that
    the periodic transform does not wrap: waves slower than x / pad would), and transformed; each frequency below
    omega_max [rad/s] goes through the propagating mode and `modes` evanescent ones."""
    x, t = np.atleast_1d(np.asarray(x, dtype=float)), np.atleast_1d(np.asarray(t, dtype=float))
    if depth <= 0 or g <= 0 or omega_max <= 0 or modes < 0 or (x < 0).any() or (t < 0).any():
        raise ValueError("piston_elevation needs depth, g, omega_max > 0, modes >= 0 and x, t >= 0")
    dt = 0.25 * math.pi / omega_max  # 4 samples per period of the highest frequency kept
    t_end = float(t.max())
    ts = np.arange(0.0, t_end + 1.0 + pad, dt)
    end = np.clip(ts - t_end, 0.0, 1.0)  # 0 up to t_end, 1 from a second later
    paddle = np.asarray(position(ts), dtype=float) * 0.5 * (1.0 + np.cos(math.pi * end))
    spectrum = np.fft.rfft(paddle)
    omega = 2 * math.pi * np.fft.rfftfreq(len(ts), dt)
    keep = (omega > 0) & (omega < omega_max)
    w = omega[keep][:, None]
    high = 2.0 * np.maximum(w**2 / g, w / math.sqrt(g * depth))  # f > 0 there: tanh(kh) >= min(1, kh) / 2
    k0 = _bisect(lambda k: g * k * np.tanh(k * depth) - w**2, np.full_like(w, 1e-12), high)
    n = np.arange(1, modes + 1)[None, :]
    tiny = 1e-9  # tan's pole and zero bound each evanescent root
    low, high = np.broadcast_arrays(((n - 0.5) * math.pi + tiny) / depth, (n * math.pi - tiny) / depth, w)[:2]
    kn = _bisect(lambda k: w**2 + g * k * np.tan(k * depth), low, high)
    f0 = piston_transfer(k0 * depth)
    knh = kn * depth
    fn = 2.0 * (1.0 - np.cos(2 * knh)) / (np.sin(2 * knh) + 2 * knh)
    eta = np.empty((len(x), len(t)))
    for i, xi in enumerate(x):
        transfer = np.zeros(len(omega), dtype=complex)
        transfer[keep] = (-1j * f0 * np.exp(1j * k0 * xi))[:, 0] + (fn * np.exp(-kn * xi)).sum(axis=1)
        # numpy's transform is e^{+i omega t}: the e^{-i omega t} transfer enters conjugated
        eta[i] = np.interp(t, ts, np.fft.irfft(np.conj(transfer) * spectrum, len(ts)))
    return eta


def piston_transfer(kh):
    """Biesel's H/S for a piston wavemaker (kh a number or an array)."""
    kh = np.minimum(kh, 350.0)  # cosh/sinh overflow beyond; the ratio is 2 to machine precision long before
    ratio = 2.0 * (np.cosh(2 * kh) - 1.0) / (np.sinh(2 * kh) + 2 * kh)
    return float(ratio) if np.ndim(ratio) == 0 else ratio


def group_velocity(k: float, depth: float, g: float = 9.81) -> float:
    omega = math.sqrt(g * k * math.tanh(k * depth))
    two_kh = 2 * k * depth
    ratio = two_kh / math.sinh(two_kh) if two_kh < 700 else 0.0
    return 0.5 * omega / k * (1.0 + ratio)


@dataclass(frozen=True)
class PistonWave:
    """A regular wave made by a piston: H [m], period T [s] in water of depth h [m], ramped over `ramp_periods`
    with a half-cosine ramp r(t) = (1 - cos(pi t / t_ramp)) / 2."""

    height: float
    period: float
    depth: float
    g: float = 9.81
    ramp_periods: float = 2.0
    phase: float = 0.0  # added to omega t [rad]

    @classmethod
    def from_length(cls, height: float, length: float, depth: float, g: float = 9.81, **kw) -> "PistonWave":
        k = 2 * math.pi / length
        omega = math.sqrt(g * k * math.tanh(k * depth))
        return cls(height, 2 * math.pi / omega, depth, g, **kw)

    @property
    def omega(self) -> float:
        return 2 * math.pi / self.period

    @property
    def k(self) -> float:
        return wave_number(self.omega, self.depth, self.g)

    @property
    def length(self) -> float:
        return 2 * math.pi / self.k

    @property
    def stroke(self) -> float:
        """Full stroke S = H / (H/S)."""
        return self.height / piston_transfer(self.k * self.depth)

    @property
    def celerity(self) -> float:
        return self.omega / self.k

    @property
    def group_velocity(self) -> float:
        return group_velocity(self.k, self.depth, self.g)

    def ramp(self, t):
        """r(t) and dr/dt."""
        t = np.asarray(t, dtype=float)
        tr = self.ramp_periods * self.period
        if tr <= 0:
            return np.ones_like(t), np.zeros_like(t)
        inside = (t > 0) & (t < tr)
        r = np.where(t >= tr, 1.0, np.where(inside, 0.5 * (1 - np.cos(np.pi * t / tr)), 0.0))
        dr = np.where(inside, 0.5 * np.pi / tr * np.sin(np.pi * t / tr), 0.0)
        return r, dr

    def position(self, t):
        """Paddle displacement X(t) [m]."""
        r, _ = self.ramp(t)
        return r * 0.5 * self.stroke * np.sin(self.omega * np.asarray(t, dtype=float) + self.phase)

    def velocity(self, t):
        """Paddle velocity dX/dt [m/s]."""
        t = np.asarray(t, dtype=float)
        r, dr = self.ramp(t)
        a = 0.5 * self.stroke
        return dr * a * np.sin(self.omega * t + self.phase) + r * a * self.omega * np.cos(self.omega * t + self.phase)

    def elevation(self, x, t):
        """Linear-theory elevation of the fully developed wave, eta = (H/2) cos(k x - omega t - phase)."""
        return 0.5 * self.height * np.cos(self.k * np.asarray(x) - self.omega * np.asarray(t) - self.phase)
