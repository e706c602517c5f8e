"""Paddle motion of the piston wavemaker: a regular linear wave, or a position series from a file."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from ..errors import CaseError
from .waves import PistonWave


class SeriesMotion:
    """X(t) from a file of (t, X) rows, a not-a-knot cubic spline; velocity its derivative; X(t0) before the first
    row and the last value after the end."""

    def __init__(self, t: np.ndarray, x: np.ndarray, source: str):
        if len(t) < 4 or np.any(np.diff(t) <= 0):
            raise CaseError(f"wavemaker.series {source!r}: needs at least 4 rows with increasing times")
        self.t0, self.t1 = float(t[0]), float(t[-1])
        self.spline = CubicSpline(t, x)
        self.source = source

    @classmethod
    def from_file(cls, path: Path) -> "SeriesMotion":
        try:
            rows = [line.replace(",", " ").split() for line in path.read_text().splitlines()]
        except OSError as e:
            raise CaseError(f"wavemaker.series {str(path)!r} cannot be read: {e}") from None
        data = []
        for number, row in enumerate(rows, 1):
            if not row or row[0].startswith("#") or row[0][0].isalpha():
                continue
            try:
                data.append([float(row[0]), float(row[1])])
            except (ValueError, IndexError):
                raise CaseError(f"wavemaker.series {str(path)!r} line {number}: expected two numbers, t and X") from None
        data = np.array(data)
        if data.size == 0:
            raise CaseError(f"wavemaker.series {str(path)!r} holds no (t, X) rows")
        return cls(data[:, 0], data[:, 1], str(path))

    def position(self, t: float) -> float:
        return float(self.spline(min(max(t, self.t0), self.t1)))

    def velocity(self, t: float) -> float:
        if t < self.t0 or t > self.t1:
            return 0.0
        return float(self.spline(t, 1))

    def reach(self) -> float:
        """The farthest the paddle goes behind its rest position, >= 0 [m] (the spline sampled 20 times per row)."""
        t = np.linspace(self.t0, self.t1, 20 * len(self.spline.x))
        return float(max(0.0, -self.spline(t).min()))


class RegularMotion:
    """The paddle of a regular wave, X(t) = r(t) (S/2) sin(omega t + phase) (PistonWave), for one time at a time.

    The solver asks for X and dX/dt twice a step on the run's critical path (the device waits): PistonWave's array
    methods solve the dispersion relation again for the stroke on every call (tens of microseconds each;
    bench/NOTES.md). These scalar versions keep the constants and repeat the array methods'
    operations in the same order with numpy's scalar functions, so they give the same numbers bit for bit
    (tests/test_waves.py)."""

    def __init__(self, wave: PistonWave):
        self.wave = wave
        self._stroke = float(wave.stroke)
        self._omega = float(wave.omega)
        self._phase = float(wave.phase)
        self._ramp_time = float(wave.ramp_periods * wave.period)

    def _ramp(self, t: float) -> tuple[float, float]:
        """r(t) and dr/dt, as PistonWave.ramp."""
        tr = self._ramp_time
        if tr <= 0 or t >= tr:
            return 1.0, 0.0
        if t > 0:
            return float(0.5 * (1 - np.cos(np.pi * t / tr))), float(0.5 * np.pi / tr * np.sin(np.pi * t / tr))
        return 0.0, 0.0

    def position(self, t: float) -> float:
        r, _ = self._ramp(t)
        return float(r * 0.5 * self._stroke * np.sin(self._omega * t + self._phase))

    def velocity(self, t: float) -> float:
        r, dr = self._ramp(t)
        a = 0.5 * self._stroke
        w, arg = self._omega, self._omega * t + self._phase
        return float(dr * a * np.sin(arg) + r * a * w * np.cos(arg))

    def reach(self) -> float:
        """The farthest the paddle goes behind its rest position [m]: half the stroke."""
        return 0.5 * float(self.wave.stroke)


def still_water_depth(case) -> float:
    """The water's depth at the paddle: wavemaker.depth, or (0) the top of the fluid blocks. A given depth must lie
    between one particle spacing and the tank's height (CaseError otherwise: a depth under a spacing holds no
    particle row, and the wave's formulas divide by k h)."""
    depth = case.wavemaker.depth
    if not depth:
        return max(block.y[1] for block in case.fluid)
    if not case.spacing <= depth <= case.tank.height:
        raise CaseError(f"wavemaker.depth = {depth:g} m is out of range: allowed 0 (the top of the fluid blocks) or "
                        f"[{case.spacing:g}, {case.tank.height:g}] m (particles.spacing to tank.height)")
    return depth


def regular_wave(case) -> PistonWave:
    w = case.wavemaker
    g = math.hypot(*case.physics.gravity)
    depth = still_water_depth(case)
    if w.height <= 0:
        raise CaseError("wavemaker.height must be > 0 for a regular wave")
    if w.period > 0:
        return PistonWave(w.height, w.period, depth, g, w.ramp_periods, w.phase)
    if w.length > 0:
        return PistonWave.from_length(w.height, w.length, depth, g, ramp_periods=w.ramp_periods, phase=w.phase)
    raise CaseError("wavemaker.period or wavemaker.length must be > 0 for a regular wave")


def paddle_motion(case):
    """The motion of the wavemaker of a case, or None."""
    w = case.wavemaker
    if w.kind == "none":
        return None
    if w.kind == "regular":
        return RegularMotion(regular_wave(case))
    if not w.series:
        raise CaseError("wavemaker.kind = 'series' needs wavemaker.series, a CSV file of t and X")
    path = Path(w.series)
    if not path.is_absolute() and case.path:
        path = Path(case.path).parent / path
    return SeriesMotion.from_file(path)
