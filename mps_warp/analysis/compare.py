"""Compare two runs of the same case: gauge and body histories, within stated tolerances.

    mps-warp compare RUN_A RUN_B [--from T] [--amplitude 0.05] [--phase 10]

What it is for: an optimisation (a preconditioner, a looser PPE tolerance, graph capture, another device) must
leave the answers as they were. For each wave gauge and each body's roll angle that both runs hold it compares,
over the common times from `--from` on (default: the end of the wavemaker's ramp, else 0):
- the first harmonic at the wave's frequency (the case's regular wave; otherwise the largest harmonic of run A
  over 0.2-5 Hz): the amplitude ratio B / A and the phase of B behind A;
- the RMS difference, divided by the first-harmonic amplitude of A.
The runs agree when every amplitude ratio is within `--amplitude` of 1 and every phase within `--phase` degrees;
the RMS difference is printed, not judged (it adds the two). Exit status 0 when they agree, 4 when they do not,
2 when they cannot be compared (a folder without results.h5, no common series, too few common samples).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import CaseError
from ..io.results import read_results
from ..physics.wavemaker import regular_wave
from .signals import dominant_omega, harmonic

EXIT_DIFFERENT = 4


@dataclass
class SeriesComparison:
    name: str
    amplitude_a: float
    amplitude_ratio: float  # |A_B| / |A_A| of the first harmonic
    phase: float  # phase of B behind A [deg]
    rms: float  # RMS(B - A) / |A_A|
    samples: int

    def agrees(self, amplitude_tol: float, phase_tol: float) -> bool:
        return abs(self.amplitude_ratio - 1.0) <= amplitude_tol and abs(self.phase) <= phase_tol


def _series(path: Path) -> tuple[dict, dict[str, tuple[np.ndarray, np.ndarray]], str]:
    """The case and every history of a run: gauges `gauge <name>` [m], bodies `body <name> angle` [deg]."""
    r = read_results(path)
    out = {f"gauge {name}": (r.gauge_time, eta) for name, (_, eta) in r.gauges.items()}
    out.update({f"body {name} angle": (b["time"], np.degrees(b["angle"])) for name, b in r.bodies.items()})
    return r.case, out, r.status


def compare_series(name: str, ta, ya, tb, yb, start: float, omega: float | None) -> SeriesComparison | None:
    """B against A over their common times >= start (B interpolated onto A's times). None if under 10 samples."""
    end = min(ta[-1], tb[-1])
    sel = (ta >= start) & (ta <= end) & np.isfinite(ya)
    ts, ys = ta[sel], ya[sel]
    good = np.isfinite(yb)
    if len(ts) < 10 or good.sum() < 10:
        return None
    ys_b = np.interp(ts, tb[good], yb[good])
    if omega is None:
        omega = dominant_omega(ts, ys)
    a = harmonic(ts, ys - ys.mean(), omega)
    b = harmonic(ts, ys_b - ys_b.mean(), omega)
    if abs(a) == 0:
        return SeriesComparison(name, 0.0, float("inf") if abs(b) > 0 else 1.0, 0.0, float("inf"), len(ts))
    phase = math.degrees(np.angle(b / a))  # report.harmonic's e^{-i w t}: B delayed by tau has arg(B / A) = w tau
    return SeriesComparison(name, abs(a), abs(b) / abs(a), phase,
                            float(np.sqrt(np.mean((ys_b - ys) ** 2)) / abs(a)), len(ts))


def compare(run_a, run_b, start: float | None = None, amplitude_tol: float = 0.05, phase_tol: float = 10.0,
            log=print) -> tuple[bool, list[SeriesComparison]]:
    case_a, series_a, status_a = _series(Path(run_a))
    _, series_b, status_b = _series(Path(run_b))
    common = [name for name in series_a if name in series_b]
    if not common:
        raise CaseError(f"{run_a} and {run_b} have no gauge or body in common: nothing to compare")
    omega = None
    if case_a.wavemaker.kind == "regular":
        wave = regular_wave(case_a)
        omega = wave.omega
        if start is None:
            start = wave.ramp_periods * wave.period
    start = 0.0 if start is None else float(start)
    log(f"B = {run_b} ({status_b}) against A = {run_a} ({status_a}), from t = {start:g} s; bounds: amplitude "
        f"within {100 * amplitude_tol:g} %, phase within {phase_tol:g} deg")
    rows = []
    for name in common:
        ta, ya = series_a[name]
        tb, yb = series_b[name]
        c = compare_series(name, ta, ya, tb, yb, start, omega)
        if c is None:
            log(f"  {name}: fewer than 10 common samples after t = {start:g} s: not compared")
            continue
        rows.append(c)
        unit = "deg" if "angle" in name else "mm"
        scale = 1.0 if "angle" in name else 1000.0
        log(f"  {name}: first harmonic {scale * c.amplitude_a:.4g} {unit} (A), B/A {c.amplitude_ratio:.4f} "
            f"({100 * (c.amplitude_ratio - 1):+.2f} %), B behind A {c.phase:+.2f} deg, RMS(B - A) {c.rms:.3f} of A's "
            f"amplitude, {c.samples} samples: {'ok' if c.agrees(amplitude_tol, phase_tol) else 'DIFFERENT'}")
    if not rows:
        raise CaseError("no series has 10 common samples after the start time: nothing to compare")
    agree = all(c.agrees(amplitude_tol, phase_tol) for c in rows)
    log("the runs agree within the bounds" if agree else "the runs DIFFER beyond the bounds")
    return agree, rows
