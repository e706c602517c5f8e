"""Wave-gauge report: elevation against linear theory in the steady window, and the beach's reflection.

    mps-warp report RUN_DIR [--gauge NAME] [--png FILE]

The steady window at a gauge x opens when the fully ramped wave has arrived, t0 = t_ramp + x / c_g + T, and
closes before the first reflection from the beach comes back, t1 = (2 x_toe - x) / c_g (or at the end of the
run). In it: wave height (mean zero-up-crossing height), period (mean up-crossing period), phase error of the
first harmonic's phase lag behind theory, and the RMS difference from theory divided by H/2.

A run of still water (wavemaker.kind = "none") is reported against zero instead: each gauge's level, its means
over consecutive windows of STILL_WINDOW seconds and their worst against STILL_TOLERANCE spacings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import CaseError
from ..io.results import read_results
from ..physics.wavemaker import regular_wave
from ..physics.waves import piston_elevation
from .body_report import body_report
from .signals import harmonic, smooth, spectral_period, zero_upcrossings


STILL_WINDOW = 1.0  # s: still water's level is judged by its means over windows this long
STILL_TOLERANCE = 0.1  # l0: the worst such mean allowed at a gauge (issue 24's goal for still water)


@dataclass
class StillLevel:
    """A gauge's level in still water [m] (eta, the still-water level's offset): its mean over the run and its means
    over consecutive windows (the last only if whole; `starts` their start times [s], `window` their length [s])."""
    name: str
    x: float
    mean: float
    starts: tuple[float, ...]
    means: tuple[float, ...]
    window: float

    @property
    def low(self) -> float:
        return min(self.means)

    @property
    def high(self) -> float:
        return max(self.means)

    @property
    def worst(self) -> float:
        return max(abs(self.low), abs(self.high))


def still_levels(t, gauges, window: float | None = None) -> list[StillLevel]:
    """Each gauge's StillLevel over windows of `window` seconds (default STILL_WINDOW), the gauges in order of x.
    Needs a record of at least one window."""
    window = STILL_WINDOW if window is None else window
    t = np.asarray(t, dtype=float)
    sample = float(np.median(np.diff(t))) if t.size > 1 else 0.0  # a window short of its end by a sample is whole
    edges = np.arange(t[0], t[-1] + 1.5 * sample + 1e-9 * window, window)
    if edges.size < 2:
        raise CaseError(f"still water is judged over windows of {window:g} s: the record holds "
                        f"{t[-1] - t[0]:.3g} s")
    out = []
    for name, (x, eta) in sorted(gauges.items(), key=lambda item: item[1][0]):
        eta = np.asarray(eta, dtype=float)
        means = tuple(float(eta[(t >= a) & (t < b)].mean()) for a, b in zip(edges[:-1], edges[1:]))
        out.append(StillLevel(name, x, float(eta.mean()), tuple(edges[:-1]), means, window))
    return out


def still_water_report(case, t, gauges, log=print) -> list[StillLevel]:
    """Still water's level at every gauge against zero (in mm and spacings), and the verdict against
    STILL_TOLERANCE l0 for the worst window mean."""
    l0 = case.particles.spacing
    levels = still_levels(t, gauges)
    log(f"  still water ({t[-1] - t[0]:.3g} s): each gauge's level against 0, its means over "
        f"{STILL_WINDOW:g} s windows (l0 = {1000 * l0:g} mm)")
    for lv in levels:
        log(f"  {lv.name} (x = {lv.x:g} m): mean {1000 * lv.mean:+.3f} mm ({lv.mean / l0:+.3f} l0), "
            f"window means {1000 * lv.low:+.3f} to {1000 * lv.high:+.3f} mm ({lv.low / l0:+.3f} to "
            f"{lv.high / l0:+.3f} l0)")
    worst = max(levels, key=lambda lv: lv.worst)
    verdict = "within" if worst.worst <= STILL_TOLERANCE * l0 else "OUTSIDE"
    log(f"  worst window mean {worst.worst / l0:.3f} l0 at {worst.name}: {verdict} {STILL_TOLERANCE:g} l0")
    return levels


@dataclass
class GaugeReport:
    name: str
    x: float
    window: tuple[float, float]
    height: float  # mean zero-up-crossing height [m]
    period: float  # mean up-crossing period [s]
    waves: int  # whole waves in the window
    phase_lag: float  # first harmonic, positive where the simulated wave arrives after theory's [deg]
    rms_error: float  # RMS(eta - eta_theory) / (H/2)
    height_theory: float
    period_theory: float
    harmonic_height: float = float("nan")  # 2 |A| of the least-squares first harmonic at the paddle's frequency [m]
    spectral_period: float = float("nan")  # period of the largest least-squares harmonic over 0.5-2 f_paddle [s]
    # against the complete linear solution of the paddle's motion (waves.piston_elevation: ramp and near field)
    harmonic_height_linear: float = float("nan")  # its first harmonic in the window, 2 |A| [m]
    phase_lag_linear: float = float("nan")  # the simulation's first harmonic behind its [deg]

    def text(self) -> str:
        return (f"{self.name} (x = {self.x:g} m), window {self.window[0]:.2f}-{self.window[1]:.2f} s, {self.waves} "
                f"waves: H = {1000 * self.height:.2f} mm (theory {1000 * self.height_theory:.2f}, "
                f"{100 * (self.height / self.height_theory - 1):+.1f} %), T = {self.period:.4f} s (theory "
                f"{self.period_theory:.4f}, {100 * (self.period / self.period_theory - 1):+.2f} %), phase lag "
                f"{self.phase_lag:+.1f} deg, RMS error {self.rms_error:.3f} H/2; first harmonic H1 = "
                f"{1000 * self.harmonic_height:.2f} mm ({100 * (self.harmonic_height / self.height_theory - 1):+.1f} %), "
                f"spectral T = {self.spectral_period:.4f} s" + (
                    f"; against the complete linear solution (ramp, near field; H1 {1000 * self.harmonic_height_linear:.2f} mm): "
                    f"H1 {100 * (self.harmonic_height / self.harmonic_height_linear - 1):+.1f} %, phase lag "
                    f"{self.phase_lag_linear:+.1f} deg" if np.isfinite(self.phase_lag_linear) else ""))


def analyse_gauge(t, eta, x, wave, window, name="gauge", linear=None) -> GaugeReport:
    """Heights and periods by zero up-crossings of the signal smoothed over T/20 (particle noise would add false
    crossings); phase, RMS error, the first-harmonic height and the spectral period from the raw signal. `linear`,
    if given, is the complete linear solution at the gauge at the times t (waves.piston_elevation): the first
    harmonic is compared with its too."""
    sel = (t >= window[0]) & (t <= window[1]) & np.isfinite(eta)
    ts, es = t[sel], eta[sel] - np.nanmean(eta[sel])
    if len(ts) < 10:
        raise CaseError(f"{name}: the steady window {window[0]:.2f}-{window[1]:.2f} s holds no data")
    smooth_es = smooth(ts, es, wave.period / 20)
    up = zero_upcrossings(ts, smooth_es)
    heights = [np.ptp(smooth_es[(ts >= a) & (ts < b)]) for a, b in zip(up[:-1], up[1:])]
    theory = wave.elevation(x, ts)
    a_sim, a_th = harmonic(ts, es, wave.omega), harmonic(ts, theory, wave.omega)
    phase = math.degrees(np.angle(a_sim / a_th)) if abs(a_sim) > 0 else float("nan")
    height_linear = phase_linear = float("nan")
    if linear is not None:
        a_linear = harmonic(ts, np.asarray(linear)[sel], wave.omega)
        height_linear = 2 * abs(a_linear)
        phase_linear = math.degrees(np.angle(a_sim / a_linear)) if abs(a_sim) * abs(a_linear) > 0 else float("nan")
    return GaugeReport(
        name, x, window, float(np.mean(heights)) if heights else float("nan"),
        float(np.mean(np.diff(up))) if len(up) > 1 else float("nan"), len(heights), phase,
        float(np.sqrt(np.mean((eta[sel] - theory) ** 2)) / (0.5 * wave.height)), wave.height, wave.period,
        2 * abs(a_sim), spectral_period(ts, es, wave.omega), height_linear, phase_linear)


def arrived_period(t, eta, wave, start: float) -> float:
    """The mean zero-up-crossing period from `start` (the fully ramped wave's arrival) to the end of the record, the
    beach's reflection included (it has the paddle's frequency); NaN with fewer than two whole waves."""
    sel = (t >= start) & np.isfinite(eta)
    if sel.sum() < 10:
        return math.nan
    ts = t[sel]
    up = zero_upcrossings(ts, smooth(ts, eta[sel] - np.mean(eta[sel]), wave.period / 20))
    return float(np.mean(np.diff(up))) if len(up) > 2 else math.nan


def fitted_wavenumber(reports: list[GaugeReport], wave, lag: str = "phase_lag") -> float | None:
    """The simulated wave's wavenumber [1/m] from the first-harmonic phases of three or more gauges: the phase of
    the simulation is k x + lag(x), so k_sim = k + d lag / dx, fitted by least squares after unwrapping the lags in
    x order (gauges closer than half a wavelength apart unwrap unambiguously). None with fewer than three gauges or
    a span under a quarter wavelength. `lag` = "phase_lag_linear" takes the lags behind the complete linear
    solution instead of the progressive wave (whose phase runs as k x only far from the paddle)."""
    rows = sorted((r.x, getattr(r, lag)) for r in reports if np.isfinite(getattr(r, lag)))
    if len(rows) < 3 or rows[-1][0] - rows[0][0] < 0.25 * wave.length:
        return None
    x, lags = np.array(rows).T
    slope = np.polyfit(x, np.unwrap(np.radians(lags)), 1)[0]
    return float(wave.k + slope)


def reflection_point(case, wave) -> float:
    """Where the beach returns the wave, for the report's windows: the x at which the depth over the slope falls to
    half a wavelength (a linear wave feels the bottom from there on), held between the toe and the still-water
    shoreline; the toe for a wave longer than twice the depth. Infinite without a beach."""
    beach = case.beach
    if not beach.enabled:
        return math.inf
    shoreline = beach.toe + wave.depth / beach.slope
    return float(min(shoreline, beach.toe + max(0.0, wave.depth - 0.5 * wave.length) / beach.slope))


def steady_window(case, wave, x: float, t_end: float) -> tuple[float, float]:
    """The fully ramped incident wave at x, before the beach's first reflection comes back: from t_ramp + x / c_g +
    T to (2 x_r - x) / c_g (reflection_point), or the run's end."""
    t0 = wave.ramp_periods * wave.period + x / wave.group_velocity + wave.period
    t1 = min(t_end, (2 * reflection_point(case, wave) - x) / wave.group_velocity)
    return t0, t1


def standing_window(case, wave, xs, t_end: float) -> tuple[float, float]:
    """Where the incident and the reflected wave are both fully ramped at every gauge in xs: from t_ramp + T + (2 x_r
    - min xs) / c_g to the run's end (the re-reflection from the paddle is taken as absorbed)."""
    t0 = (wave.ramp_periods + 1) * wave.period + (2 * reflection_point(case, wave) - min(xs)) / wave.group_velocity
    return t0, t_end


@dataclass
class Separation:
    """Incident and reflected first harmonics from several gauges (least squares, Mansard & Funke 1980)."""
    incident_height: float  # 2 |a_I| [m]
    reflected_height: float  # 2 |a_R| [m]
    reflection: float  # |a_R| / |a_I|
    condition: float  # the fit's condition number (large: gauges about half a wavelength apart)
    residual: float  # RMS of the gauges' harmonics not explained by the two waves, over |a_I|
    window: tuple[float, float]
    gauges: int
    k: float  # the wavenumber the fit used [1/m]


def alias_free_range(xs, k: float, margin: float = 0.05) -> tuple[float, float]:
    """The wavenumbers the gauges at xs tell apart from their aliases, around k. Gauges on a common spacing d read a
    wave e^{ik'x} exactly as e^{-i(2 pi n / d - k')x}: an incident wave as a reflected one mirrored at a multiple of
    pi / d. So the fit of the wavenumber stays between the two multiples of pi / d around k, less `margin` of pi / d
    at either end (where the incident and the reflected columns become one). (0, inf) for gauges with no common
    spacing."""
    xs = np.sort(np.asarray(xs, dtype=float))
    gaps = np.diff(xs)
    if gaps.size == 0 or gaps.min() <= 0:
        return 0.0, math.inf
    for n in range(1, 9):  # the largest common spacing: the smallest gap or a fraction of it
        d = gaps.min() / n
        steps = (xs - xs[0]) / d
        if np.allclose(steps, np.round(steps), atol=1e-6):
            nyquist = math.pi / d
            cell = math.floor(k / nyquist)
            return (cell + margin) * nyquist, (cell + 1 - margin) * nyquist
    return 0.0, math.inf


def separate(t, etas, xs, wave, window, k: float | None = None, fit_k: bool = False) -> Separation:
    """The first harmonic A(x) = a_I e^{ikx} + a_R e^{-ikx} fitted to the gauges' harmonics at the wave's frequency
    over the window (eta = Re[A e^{-i w t}]). k is linear theory's unless given; with fit_k (three or more gauges)
    it is the one, within 30 % of theory's and on theory's side of the gauges' aliases (alias_free_range), that
    leaves the least residual, so that a simulated wave of another length is still separated. Two gauges give the
    exact two-gauge solution of Goda & Suzuki (1976); more give the least-squares one of Mansard & Funke (1980)."""
    sel = (t >= window[0]) & (t <= window[1])
    xs = np.asarray(xs, dtype=float)
    A = np.array([harmonic(t[sel], np.asarray(e)[sel], wave.omega) for e in etas])

    def fit(kk):
        M = np.stack([np.exp(1j * kk * xs), np.exp(-1j * kk * xs)], axis=1)
        a = np.linalg.lstsq(M, A, rcond=None)[0]
        return M, a, float(np.sqrt(np.mean(np.abs(M @ a - A) ** 2)))

    k = wave.k if k is None else k
    if fit_k and len(xs) >= 3:
        from scipy.optimize import minimize_scalar

        lo, hi = alias_free_range(xs, k)
        grid = np.linspace(max(0.7 * k, lo), min(1.3 * k, hi), 121)
        k0 = grid[int(np.argmin([fit(kk)[2] for kk in grid]))]
        step = grid[1] - grid[0]
        k = float(minimize_scalar(lambda kk: fit(kk)[2], bounds=(k0 - step, k0 + step), method="bounded").x)
    M, (a_incident, a_reflected), rms = fit(k)
    return Separation(2 * abs(a_incident), 2 * abs(a_reflected), float(abs(a_reflected) / abs(a_incident)),
                      float(np.linalg.cond(M)), rms / abs(a_incident), (float(window[0]), float(window[1])),
                      len(xs), float(k))


def reflection(t, eta1, eta2, x1, x2, wave, window) -> float:
    """Two-gauge reflection coefficient (Goda & Suzuki 1976) at the wave's frequency."""
    return separate(t, [eta1, eta2], [x1, x2], wave, window).reflection


def arrival_window(case, wave, xs, t_end: float) -> tuple[float, float]:
    """From the fully ramped incident wave's arrival at the farthest gauge in xs to the run's end: the incident wave
    is steady at every gauge, the beach's reflection joins it where it returns."""
    return max(steady_window(case, wave, x, t_end)[0] for x in xs), t_end


def separate_gauges(case, wave, t, gauges, steady_reflection: bool = True) -> Separation | None:
    """The run's gauges separated into incident and reflected waves (the wavenumber fitted with three or more
    gauges): over standing_window, where the reflected wave is steady too (the reflection coefficient), or with
    steady_reflection=False over arrival_window (the incident wave's height, from earlier on). None where the window
    is shorter than two periods, or with fewer than two gauges."""
    if len(gauges) < 2 or t is None:
        return None
    xs = [x for x, _ in gauges.values()]
    window = (standing_window if steady_reflection else arrival_window)(case, wave, xs, t[-1])
    if window[1] - window[0] < 2 * wave.period:
        return None
    return separate(t, [eta for _, eta in gauges.values()], xs, wave, window, fit_k=True)


def local_incident(t, gauges, wave, window, k: float) -> dict[str, float]:
    """Each gauge's incident first-harmonic height [m]: the wave separated from that gauge and its two nearest
    neighbours (the three at an end of the row) at the wavenumber k, over the window. Needs three gauges."""
    order = sorted(gauges.items(), key=lambda item: item[1][0])
    out = {}
    for j, (name, _) in enumerate(order):
        lo = min(max(j - 1, 0), len(order) - 3)
        trio = order[lo:lo + 3]
        out[name] = separate(t, [e for _, (_, e) in trio], [x for _, (x, _) in trio], wave, window, k=k).incident_height
    return out


def load_run(folder: Path):
    """(case, gauge times or None, gauges, status) of a run with gauges or bodies (CaseError otherwise)."""
    r = read_results(folder)
    if not r.gauges and not r.bodies:
        raise CaseError(f"{str(Path(folder) / 'results.h5')!r} has no gauges and no bodies: nothing to report")
    return r.case, r.gauge_time, r.gauges, r.status


def report(folder: str | Path, png: str | Path | None = None, log=print) -> list[GaugeReport]:
    """Gauges against linear theory (if the run has gauges), then the bodies (analysis/body_report.py)."""
    folder = Path(folder)
    case, t, gauges, status = load_run(folder)
    if t is None:
        log(f"{folder}: run {status}")
        body_report(folder, case, log)
        return []
    if case.wavemaker.kind == "none":
        log(f"{folder}: run {status}; the paddle at rest")
        levels = still_water_report(case, t, gauges, log)
        png = Path(png) if png else folder / "gauges.png"
        _plot_still(png, t, gauges, levels, case.particles.spacing)
        log(f"  plot: {png}")
        body_report(folder, case, log)
        return []
    if case.wavemaker.kind != "regular":
        raise CaseError("mps-warp report compares against linear theory or, for still water, zero: it needs "
                        "wavemaker.kind = 'regular' or 'none'")
    wave = regular_wave(case)
    log(f"{folder}: run {status}; wave H = {wave.height:g} m, T = {wave.period:.4g} s, L = {wave.length:.4g} m, "
        f"depth {wave.depth:g} m, stroke S = {1000 * wave.stroke:.2f} mm, c_g = {wave.group_velocity:.3f} m/s")
    reports = []
    order = sorted(gauges.items(), key=lambda item: item[1][0])
    linear = dict(zip([name for name, _ in order], complete_linear(wave, [x for _, (x, _) in order], t)))
    for name, (x, eta) in order:
        window = steady_window(case, wave, x, t[-1])
        if window[1] - window[0] < wave.period:
            period = arrived_period(t, eta, wave, window[0])
            log(f"  {name} (x = {x:g} m): its steady window {window[0]:.2f}-{window[1]:.2f} s is shorter than a "
                "period (the run ends, or the beach's reflection arrives, too soon): height not analysed"
                + (f"; period from {window[0]:.2f} s to the end (the reflection keeps it) {period:.4f} s "
                   f"({100 * (period / wave.period - 1):+.2f} %)" if np.isfinite(period) else ""))
            continue
        r = analyse_gauge(t, eta, x, wave, window, name, linear[name])
        reports.append(r)
        log("  " + r.text())
    k_sim = fitted_wavenumber(reports, wave)
    if k_sim is not None:
        log(f"  wavenumber from the phases of {len(reports)} gauges: k = {k_sim:.3f} 1/m (linear theory "
            f"{wave.k:.3f}, {100 * (k_sim / wave.k - 1):+.1f} %), wavelength {2 * math.pi / k_sim:.3f} m (theory "
            f"{wave.length:.3f}): a wave {'longer' if k_sim < wave.k else 'shorter'} than theory's travels "
            f"{'faster' if k_sim < wave.k else 'slower'}")
        k_linear = fitted_wavenumber(reports, wave, "phase_lag_linear")
        if k_linear is not None:
            log(f"  the same against the complete linear solution (ramp and near field): "
                f"k = {k_linear:.3f} 1/m ({100 * (k_linear / wave.k - 1):+.1f} %)")
    if len(gauges) >= 2:
        for steady in (False, True):
            sep = separate_gauges(case, wave, t, gauges, steady_reflection=steady)
            what = ("the reflected wave steady too" if steady else "the incident wave steady at every gauge")
            if sep is None:
                log(f"  incident and reflected waves, {what}: the run ends too soon (two periods needed)")
                continue
            log(f"  incident and reflected waves from {sep.gauges} gauges, {what} (least squares, "
                f"{sep.window[0]:.2f}-{sep.window[1]:.2f} s, condition {sep.condition:.1f}, residual "
                f"{sep.residual:.3f}, k = {sep.k:.3f} 1/m, {100 * (sep.k / wave.k - 1):+.1f} % of theory's): "
                f"incident H1 = {1000 * sep.incident_height:.2f} mm ({100 * (sep.incident_height / wave.height - 1):+.1f}"
                f" % of theory's), reflection coefficient {sep.reflection:.3f}")
            if not steady and len(gauges) >= 3:
                local = local_incident(t, gauges, wave, sep.window, sep.k)
                log("    incident H1 at each gauge (with its two neighbours): " + ", ".join(
                    f"{n} {100 * (h / wave.height - 1):+.1f} %" for n, h in local.items()))
    png = Path(png) if png else folder / "gauges.png"
    _plot(png, t, gauges, linear, reports)
    log(f"  plot: {png}")
    body_report(folder, case, log)
    return reports


def complete_linear(wave, xs, t) -> np.ndarray:
    """The complete linear solution (waves.piston_elevation) at the gauges xs (the paddle, the tank's left wall,
    rests at x = 0) at the times t; frequencies up to 12 times the paddle's are kept."""
    return piston_elevation(wave.position, np.maximum(np.asarray(xs, dtype=float), 0.0), np.maximum(t, 0.0),
                            wave.depth, wave.g, omega_max=12 * wave.omega)


def _gauge_figure(png, t, gauges, draw, row_height: float = 2.6):
    """One panel per gauge in order of x, its record in mm and whatever draw(ax, name) adds, saved to png."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    order = sorted(gauges.items(), key=lambda item: item[1][0])
    fig, axes = plt.subplots(len(order), 1, figsize=(9, row_height * len(order)), squeeze=False)
    for ax, (name, (x, eta)) in zip(axes[:, 0], order):
        ax.plot(t, 1000 * np.asarray(eta), lw=0.8, label="mps-warp")
        draw(ax, name)
        ax.set_ylabel(f"{name} x = {x:g} m\neta [mm]")
        ax.legend(loc="upper left", fontsize=8)
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def _plot(png, t, gauges, linear, reports):
    windows = {r.name: r.window for r in reports}  # every gauge is drawn; its steady window shaded where it has one

    def draw(ax, name):
        ax.plot(t, 1000 * linear[name], "k--", lw=0.8, label="linear theory (the paddle's motion, near field included)")
        if name in windows:
            ax.axvspan(*windows[name], color="0.9", zorder=0)

    _gauge_figure(png, t, gauges, draw)


def _plot_still(png, t, gauges, levels, l0):
    by_name = {lv.name: lv for lv in levels}
    band = 1000 * STILL_TOLERANCE * l0

    def draw(ax, name):
        lv = by_name[name]
        ax.axhspan(-band, band, color="0.9", zorder=0, label=f"+-{STILL_TOLERANCE:g} l0, the window means' bound")
        ax.stairs(1000 * np.array(lv.means), np.append(lv.starts, lv.starts[-1] + lv.window), color="k", lw=1.2,
                  label=f"{lv.window:g} s means")
        ax.axhline(1000 * lv.mean, color="k", ls="--", lw=0.8, label=f"mean {1000 * lv.mean:+.3f} mm")

    _gauge_figure(png, t, gauges, draw, row_height=2.0)
