"""A run's headline figures: the numbers a sweep's table lists for each member and a study compares (wave height at
each gauge against linear theory, the body's roll, buoyancy moment and roll per unit wave slope in a regular wave,
its damped period and decrement in a decay test, the solver's effort). From results.h5 alone."""

from __future__ import annotations

import math

import numpy as np

from ..io.results import Results
from ..physics.wavemaker import regular_wave
from .body_report import decay_in_tank, gauges_in_front, roll_in_waves
from .report import analyse_gauge, arrived_period, separate, separate_gauges, steady_window

# The figures, in the sweep table's order, with their units.
UNITS = {"wave_period": "s", "wave_height": "m", "wave_number": "1/m", "steps": "", "simulated_time": "s",
         "cg_iterations": "", "H1": "m", "H1_over_H": "", "T_over_T": "", "incident_H1": "m", "incident_H1_over_H": "",
         "reflection": "", "separation_residual": "", "roll_amplitude": "deg", "roll_first_harmonic": "deg",
         "roll_per_slope": "", "moment_amplitude": "N m/m", "steady_periods": "", "roll_per_incident_slope": "",
         "damped_period": "s", "log_decrement": ""}


def headline(r: Results) -> dict[str, float]:
    """Flat {name: value}: `steps`, `simulated_time`, `cg_iterations` (mean a step); with a regular wave its
    `wave_period`, `wave_height`, `wave_number`, per gauge `<gauge>.H1` (first-harmonic height over its steady
    window), `<gauge>.H1_over_H` and `<gauge>.T_over_T` (up-crossing period over theory's, from the wave's arrival on),
    and with two or more gauges the incident wave's `incident_H1`, `incident_H1_over_H` and the fit's
    `separation_residual` (once the incident wave is steady at every gauge), and the beach's `reflection`
    coefficient (once the reflected wave is steady too; report.separate_gauges); per body, in a regular wave
    `<body>.roll_amplitude`, `.roll_first_harmonic` [deg], `.roll_per_slope`, `.moment_amplitude` and
    `.steady_periods` (the whole wave periods of the steady window they come from; 0 when the beach's reflection is
    back before one and the last two periods were taken), with two or more gauges in front of it `.incident_H1` (the
    incident wave separated there over that window: `_incident_at`) and `.roll_per_incident_slope`
    (the roll's first harmonic over k times half that height), else `<body>.damped_period` and `.log_decrement` (up to
    the return of its radiated waves: body_report.decay_in_tank). A figure the run is too short for is NaN."""
    out: dict[str, float] = {}
    steps = r.steps
    out["steps"] = float(len(steps.get("time", [])))
    out["simulated_time"] = float(steps["time"][-1]) if len(steps.get("time", [])) else 0.0
    out["cg_iterations"] = float(np.mean(steps["cg_iterations"])) if len(steps.get("cg_iterations", [])) else math.nan
    case = r.case
    wave = regular_wave(case) if case.wavemaker.kind == "regular" else None
    if wave is not None:
        out.update(wave_period=wave.period, wave_height=wave.height, wave_number=wave.k)
        t = r.gauge_time
        for name, (x, eta) in r.gauges.items():
            window = steady_window(case, wave, x, t[-1]) if t is not None and len(t) else (0.0, 0.0)
            h1 = period = math.nan
            if window[1] - window[0] >= wave.period:
                h1 = analyse_gauge(t, eta, x, wave, window, name).harmonic_height
            if t is not None and len(t):
                period = arrived_period(t, eta, wave, window[0])
            out[f"{name}.H1"] = h1
            out[f"{name}.H1_over_H"] = h1 / wave.height
            out[f"{name}.T_over_T"] = period / wave.period
        has = t is not None and len(t)
        sep = separate_gauges(case, wave, t, r.gauges, steady_reflection=False) if has else None
        ref = separate_gauges(case, wave, t, r.gauges, steady_reflection=True) if has else None
        out["incident_H1"] = sep.incident_height if sep else math.nan
        out["incident_H1_over_H"] = sep.incident_height / wave.height if sep else math.nan
        out["separation_residual"] = sep.residual if sep else math.nan
        out["reflection"] = ref.reflection if ref else math.nan
    for name, b in r.bodies.items():
        t = b["time"]
        if wave is not None:
            w = roll_in_waves(t, b["angle"], b["torque_pressure"], case, float(b["x"][0])) if len(t) > 10 else None
            for key in ("roll_amplitude", "roll_first_harmonic"):
                out[f"{name}.{key}"] = math.degrees(w[key]) if w else math.nan
            out[f"{name}.roll_per_slope"] = w["roll_per_slope"] if w else math.nan
            out[f"{name}.moment_amplitude"] = w["moment_amplitude"] if w else math.nan
            out[f"{name}.steady_periods"] = (0.0 if w["fallback"] else float(w["periods"])) if w else math.nan
            inc = _incident_at(case, name, r, wave, w["window"]) if w and not w["fallback"] else None
            out[f"{name}.incident_H1"] = inc.incident_height if inc else math.nan
            out[f"{name}.roll_per_incident_slope"] = (w["roll_first_harmonic"] / (wave.k * 0.5 * inc.incident_height)
                                                      if inc else math.nan)
        else:
            try:
                d = decay_in_tank(t, b["angle"], case, name)[0] if len(t) > 10 else None
            except (ValueError, IndexError):
                d = None
            out[f"{name}.damped_period"] = d.period if d else math.nan
            out[f"{name}.log_decrement"] = d.decrement if d else math.nan
    return out


def _incident_at(case, name: str, r: Results, wave, window: tuple[float, float]):
    """The incident wave in front of a body over its window: the first harmonics of the gauges between the paddle and
    the body (body_report.gauges_in_front) separated into an incident and a reflected wave (report.separate; the
    wavenumber fitted with three or more gauges). The incident one is what reaches the body, the paddle's
    re-reflection of the body's own reflection included. None with fewer than two such gauges or a window under two
    periods."""
    up = gauges_in_front(case, name, r.gauges)
    if r.gauge_time is None or len(up) < 2 or window[1] - window[0] < 2 * wave.period - 1e-9:
        return None
    return separate(r.gauge_time, [eta for _, eta in up], [x for x, _ in up], wave, window, fit_k=len(up) >= 3)


def unit(name: str) -> str:
    return UNITS.get(name.rsplit(".", 1)[-1], "")
