"""Floating-body report (part of `mps-warp report RUN_DIR`).

Roll decay (no wavemaker): the damped period and the logarithmic decrement from the turning points of the
angle (`decay_figures`), up to the return of the body's own radiated waves from the tank's walls or beach
(`decay_in_tank`); a PNG of the angle against time.
In waves (a regular wavemaker): the roll angle and the buoyancy restoring moment M_B (the pressure torque
about the centre of gravity) phase-averaged over the whole wave periods of the steady window at the body
(opening when the ramped wave has reached it, t_ramp + x / c_g + T, closing at the first reflection from the
beach or the run's end), as one period against t - t0; and five snapshots of the box and the water around it
at t0, t0 + T/4, ..., t0 + T for the last whole period of the run that has frames.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from ..physics.wavemaker import regular_wave, still_water_depth
from ..physics.waves import group_velocity, wave_number
from ..scene.bodies import outline
from .signals import harmonic, phase_average, smooth


@dataclass
class DecayFigures:
    period: float  # damped period [s]
    decrement: float  # logarithmic decrement
    extrema: np.ndarray  # (k, 2): time and angle [rad] of the turning points, the release included
    mean: float  # the level the angle settles to [rad]

    def text(self) -> str:
        if not len(self.extrema):
            return "no decay figures (fewer than two turning points)"
        return (f"damped period {self.period:.4f} s, logarithmic decrement {self.decrement:.4f} from "
                f"{len(self.extrema)} turning points (release at {math.degrees(self.extrema[0, 1]):.2f} deg, "
                f"settling at {math.degrees(self.mean):+.2f} deg)")


def decay_figures(t: np.ndarray, angle: np.ndarray, smoothing: float = 0.02, floor: float = 0.05) -> DecayFigures:
    """Damped period and logarithmic decrement of a decaying oscillation released from rest.

    Turning points: the release (t[0]) and every sign change of the slope of the angle smoothed over
    `smoothing` seconds whose swing from the previous turning point is at least 5 % of the first swing (particle
    noise makes small wiggles), up to the first one closer to the settling level than `floor` times the release
    angle: once the swing has decayed into the noise, later wiggles are not the body's oscillation (at the paper's
    scale 1 deg ones after 4 s would stretch the period by half: docs/bodies.md).
    The angle settles to `mean`: from the last three turning points, taken as a geometric sequence about it
    (exact for a damped sinusoid), or the average over the last quarter. Period: twice the mean time between
    successive turning points; decrement: twice the mean of ln(|a_k - mean| / |a_k+1 - mean|) over successive
    turning points (a damped sinusoid gives its exact log decrement)."""
    signal = smooth(t, angle, smoothing)
    mean = float(np.mean(angle[t >= t[0] + 0.75 * (t[-1] - t[0])]))
    slope = np.diff(signal)
    turns = [0] + list(np.flatnonzero(np.sign(slope[:-1]) * np.sign(slope[1:]) < 0) + 1)
    kept = [turns[0]]
    first_swing = None
    release = abs(angle[0] - mean)
    for k in turns[1:]:
        swing = abs(signal[k] - signal[kept[-1]])
        if first_swing is None:
            first_swing = swing
        if swing >= 0.05 * first_swing and np.sign(signal[k] - mean) != np.sign(signal[kept[-1]] - mean):
            if abs(signal[k] - mean) < floor * release:
                break  # decayed into the particle noise: later wiggles are not the body's oscillation
            kept.append(k)
    ext = np.stack([t[kept], signal[kept]], axis=1)
    ext[0, 1] = angle[0]
    if len(ext) >= 3:  # a_k - mean = A (-r)^k: the level from three successive turning points
        a0, a1, a2 = ext[-3:, 1]
        if abs(a0 + a2 - 2 * a1) > 1e-12:
            mean = float((a0 * a2 - a1 * a1) / (a0 + a2 - 2 * a1))
    if len(ext) < 2:
        return DecayFigures(float("nan"), float("nan"), ext, mean)
    period = 2.0 * float(np.mean(np.diff(ext[:, 0])))
    amplitude = np.abs(ext[:, 1] - mean)
    decrement = 2.0 * float(np.mean(np.log(amplitude[:-1] / amplitude[1:])))
    return DecayFigures(period, decrement, ext, mean)


@dataclass
class RadiationReturn:
    time: float  # after the release [s]
    distance: float  # from the body's side to the reflector and back [m]
    speed: float  # linear theory's group velocity at the body's period [m/s]
    reflector: str  # "end wall", "beach toe" or "body <name>"


def _outlines(case) -> dict[str, np.ndarray]:
    """Each body's upright polygon by the name its results carry ([[body]].name, or body<k>)."""
    return {(spec.name or f"body{k}"): outline(spec, f"body[{k}]") for k, spec in enumerate(case.body)}


def radiation_return(case, name: str, period: float) -> RadiationReturn:
    """When the waves a body radiates as it rolls are first back at it: the round trip from its side to the nearest
    reflector on either side (the tank's end walls; the beach's toe beyond the body where there is a beach, which
    reflects part of a wave; another body, which scatters it and radiates its own) at linear theory's group velocity
    of the body's period in the still water's depth. From then on a free decay is the body in its tank, not in open
    water (the paper-scale decay's swing grows again after 3.3 s: docs/bodies.md). `name` as the results call the
    body (its [[body]].name, or body<k>)."""
    shapes = _outlines(case)
    poly = shapes[name]
    left, right = float(poly[:, 0].min()), float(poly[:, 0].max())
    gaps = [(left, "end wall"), (case.tank.width - right, "end wall")]
    if case.beach.enabled and case.beach.toe > right:
        gaps.append((case.beach.toe - right, "beach toe"))
    for other, shape in shapes.items():
        if other != name:
            o_left, o_right = float(shape[:, 0].min()), float(shape[:, 0].max())
            gap = o_left - right if o_left >= right else left - o_right
            gaps.append((max(gap, 0.0), f"body {other}"))
    gap, reflector = min(gaps)
    distance = 2.0 * max(gap, 0.0)
    depth = still_water_depth(case)
    g = math.hypot(*case.physics.gravity)
    speed = group_velocity(wave_number(2 * math.pi / period, depth, g), depth, g)
    return RadiationReturn(distance / speed, distance, speed, reflector)


def decay_in_tank(t: np.ndarray, angle: np.ndarray, case, name: str) -> tuple[DecayFigures, RadiationReturn | None]:
    """`decay_figures` over the part of the run before the body's radiated waves are back (`radiation_return` at the
    damped period of the whole run, then once more at the period of the part before it). Returns the figures and the
    return; the whole run's figures and None when they are not back by the run's end; NaN figures (and the return)
    when they are back before two turning points could be seen."""
    d = decay_figures(t, angle)
    if not np.isfinite(d.period):
        return d, None
    back = None
    for _ in range(2):
        back = radiation_return(case, name, d.period)
        if back.time >= t[-1] - t[0]:
            return d, None
        keep = t <= t[0] + back.time
        d = decay_figures(t[keep], angle[keep]) if keep.sum() >= 10 else None
        if d is None or not np.isfinite(d.period):
            return DecayFigures(math.nan, math.nan, np.empty((0, 2)), math.nan), back
    return d, back


def gauges_in_front(case, name: str, gauges: dict) -> list[tuple[float, np.ndarray]]:
    """The gauges (x, elevation) between the paddle and a body's upstream side, where the incident wave that reaches
    it can be separated from its reflection (analysis/figures.py)."""
    front = float(_outlines(case)[name][:, 0].min())
    return sorted((x, eta) for x, eta in gauges.values() if x < front)


def body_window(case, x: float, t_end: float) -> tuple[float, float]:
    """The steady window of the case's regular wave at a body at x: from the fully ramped wave's arrival plus a period
    (t_ramp + x / c_g + T) to the return of the beach's reflection ((2 x_toe - x) / c_g) or t_end."""
    wave = regular_wave(case)
    t_open = wave.ramp_periods * wave.period + x / wave.group_velocity + wave.period
    t_close = t_end
    if case.beach.enabled:
        t_close = min(t_close, (2 * case.beach.toe - x) / wave.group_velocity)
    return t_open, t_close


def roll_in_waves(t: np.ndarray, angle: np.ndarray, torque: np.ndarray, case, x: float) -> dict | None:
    """A body's roll and buoyancy moment M_B in the case's regular wave, over the whole periods of the steady window
    at the body (from t_ramp + x / c_g + T to the first reflection from the beach, or the run's end; the last two
    periods when that window is shorter than one: `fallback`): the phase averages, their half ranges
    (roll_amplitude [rad], moment_amplitude [N m/m]), the roll's first harmonic at the wave's frequency [rad] and
    that per unit wave slope k H / 2 of the case's wave (linear theory's incident wave). None if the run is shorter
    than a period after the wave's arrival."""
    wave = regular_wave(case)
    t_open, t_close = body_window(case, x, t[-1])
    fallback = t_close - t_open < wave.period
    if fallback:
        t_open, t_close = max(t[0], t[-1] - 2 * wave.period), t[-1]
    roll = phase_average(t, angle, wave.period, (t_open, t_close))
    moment = phase_average(t, torque, wave.period, (t_open, t_close))
    if roll is None:
        return None
    sel = (t >= roll[3]) & (t <= t_close)
    first = abs(harmonic(t[sel], angle[sel], wave.omega))
    return {"roll": roll, "moment": moment, "periods": roll[2], "t0": roll[3], "window": (roll[3], t_close),
            "fallback": fallback, "roll_amplitude": 0.5 * float(np.nanmax(roll[1]) - np.nanmin(roll[1])),
            "moment_amplitude": 0.5 * float(np.nanmax(moment[1]) - np.nanmin(moment[1])),
            "roll_first_harmonic": float(first), "roll_per_slope": float(first / (wave.k * 0.5 * wave.height))}


def body_report(folder: Path, case, log=print) -> dict:
    results = {}
    with h5py.File(Path(folder) / "results.h5") as f:
        if "bodies" not in f:
            return results
        for name in f["bodies"]:
            g = f["bodies"][name]
            t = g["time"][:]
            if len(t) < 10:
                log(f"  body {name}: too few steps for a report ({len(t)})")
                continue
            angle = g["angle"][:]
            torque = g["torque_pressure"][:]
            png = Path(folder) / f"body_{name}.png"
            if case.wavemaker.kind == "regular":
                wave = regular_wave(case)
                w = roll_in_waves(t, angle, torque, case, float(g["x"][0]))
                if w is None:
                    log(f"  body {name}: the run is shorter than a wave period after the wave's arrival")
                    continue
                if w["fallback"]:
                    log(f"  body {name}: no steady window before the reflection; averaging the last periods")
                log(f"  body {name}: over {w['periods']} periods from t0 = {w['t0']:.2f} s: roll amplitude "
                    f"{math.degrees(w['roll_amplitude']):.2f} deg (first harmonic "
                    f"{math.degrees(w['roll_first_harmonic']):.2f} deg, {w['roll_per_slope']:.3f} per unit wave "
                    f"slope kA), M_B amplitude {w['moment_amplitude']:.3f} N m/m")
                _plot_wave(png, w["roll"], w["moment"])
                shots = Path(folder) / f"body_{name}_snapshots.png"
                if _plot_snapshots(shots, g, wave.period):
                    log(f"  snapshots: {shots}")
                results[name] = {key: w[key] for key in ("roll_amplitude", "moment_amplitude", "t0",
                                                        "roll_first_harmonic", "roll_per_slope")}
            else:
                d, back = decay_in_tank(t, angle, case, name)
                if back is not None:
                    log(f"  body {name}: the decay up to t = {t[0] + back.time:.2f} s, when its radiated waves are "
                        f"back from the {back.reflector} ({back.distance:.2f} m there and back at the group velocity "
                        f"{back.speed:.3f} m/s of its period): later the body rolls in its tank's waves")
                log(f"  body {name}: {d.text()}")
                _plot_decay(png, t, angle, d)
                results[name] = d
            log(f"  plot: {png}")
    return results


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _plot_decay(png, t, angle, d: DecayFigures):
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 3))
    ax.plot(t, np.degrees(angle), lw=0.9)
    ax.plot(d.extrema[:, 0], np.degrees(d.extrema[:, 1]), "o", ms=4)
    if np.isfinite(d.mean):
        ax.axhline(math.degrees(d.mean), color="0.6", lw=0.7)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("roll [deg]")
    ax.set_title(f"roll decay: T_d = {d.period:.3f} s, log decrement {d.decrement:.3f}", fontsize=9)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def _plot_wave(png, roll, moment):
    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(6, 5), sharex=True)
    axes[0].plot(roll[0], np.degrees(roll[1]), "-o", ms=3)
    axes[0].set_ylabel("roll [deg]")
    axes[1].plot(moment[0], moment[1], "-o", ms=3)
    axes[1].set_ylabel("M_B [N m/m]")
    axes[1].set_xlabel(f"t - t0 [s] (phase-averaged over {roll[2]} periods, t0 = {roll[3]:.2f} s)")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def _plot_snapshots(png, group, period: float) -> bool:
    frames = group["frames"]
    if len(frames) < 5:
        return False
    times = np.array([frames[k].attrs["time"] for k in frames])
    keys = list(frames)
    t_last = times[-1] - period
    if t_last < times[0]:
        return False
    plt = _pyplot()
    fig, axes = plt.subplots(1, 5, figsize=(16, 3.2), sharey=True)
    for q, ax in enumerate(axes):
        k = int(np.argmin(np.abs(times - (t_last + q * period / 4))))
        fr = frames[keys[k]]
        x, kind = fr["x"][:], fr["kind"][:]
        cog = fr.attrs["cog"]  # the frames hold a window: the body is the walls and dummies nearest the cog
        size = np.ptp(group.attrs["polygon"], axis=0).max()
        body = (kind != 0) & (np.abs(x - cog).max(axis=1) < 0.75 * size)
        ax.scatter(x[kind == 0, 0], x[kind == 0, 1], s=0.3, c=fr["pressure"][:][kind == 0], cmap="viridis")
        ax.scatter(x[body, 0], x[body, 1], s=0.5, c="k")
        ax.set_title(f"t0 + {q}T/4 (t = {times[k]:.2f} s, {math.degrees(fr.attrs['angle']):+.1f} deg)", fontsize=8)
        ax.set_xlim(cog[0] - size, cog[0] + size)
        ax.set_ylim(cog[1] - 0.6 * size, cog[1] + 0.6 * size)
        ax.set_aspect("equal")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return True
