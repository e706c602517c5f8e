"""`mps-warp report SWEEP_DIR`: a sweep's table printed; for a sweep over wave periods in a wave tank without a
body the waves against linear theory (analysis/wave_sweep.py); with a floating body the roll response: roll
amplitude per unit wave slope (first harmonic over k H/2) against the period, with the roll-decay natural period
marked and linear potential-flow theory beside it (a CSV of period_s and rao_per_wave_slope; the sweep file's
[report] names it: validation/data/roll_rao_bem.csv is the Jung box's, from Capytaine) and theory with the damping
of the decay test's logarithmic decrement ([report] decrement) added, rebuilt from the table's coefficients, or
else the table's own rao_per_wave_slope_damped.

The comparison states the MPS curve against theory at every member's period, off resonance (periods more than
15 % from theory's natural period) and at the peak, where potential theory lacks the viscous damping that the decay
test measures."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import CaseError
from ..io.sweep_table import read_manifest, read_table

PERIOD_KEY = "wavemaker.period"
OFF_RESONANCE = 0.15  # |T / T_n - 1| beyond this is off resonance
MIN_STEADY_PERIODS = 2  # whole wave periods of a member's steady window below which its RAO is flagged


def read_theory(path: str | Path) -> dict:
    """The theory table: columns by name as float arrays, and "meta": the `key = value` pairs of its # lines."""
    path = Path(path)
    if not path.exists():
        raise CaseError(f"the sweep's [report] theory file {str(path)!r} does not exist")
    text = path.read_text().splitlines()
    meta = {}
    for line in text:
        if line.startswith("#"):
            for part in line.lstrip("#").split(";"):
                key, eq, value = part.partition("=")
                if eq:
                    try:
                        meta[key.strip()] = float(value)
                    except ValueError:
                        meta[key.strip()] = value.strip()
    lines = [line for line in text if line.strip() and not line.startswith("#")]
    header = [h.strip() for h in lines[0].split(",")]
    data = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    table = {name: data[:, k] for k, name in enumerate(header)}
    if "period_s" not in table or "rao_per_wave_slope" not in table:
        raise CaseError(f"{str(path)!r} needs columns period_s and rao_per_wave_slope")
    table["meta"] = meta
    return table


def theory_with_decrement(table: dict, decrement: float, g: float = 9.8) -> np.ndarray | None:
    """Theory's roll RAO per unit wave slope with a linear damping added that gives the logarithmic `decrement` at
    theory's natural period: zeta = delta / sqrt(4 pi^2 + delta^2), B = 2 zeta omega_n (I + A44) at omega_n, the
    extra over the radiation damping added at every period. Needs the coefficient columns (A44, B44, F4, C44, k)
    and the body's inertia in the table's header; None without them."""
    need = ("A44_kgm2_per_m", "B44_Nms_per_m", "F4_abs_Nm_per_m_per_m", "C44_Nm_per_m_per_rad", "k_1_m")
    inertia = table.get("meta", {}).get("inertia_kgm2_per_m")
    if not all(n in table for n in need) or not isinstance(inertia, float):
        return None
    T, A, B, F, C, k = (table[n] for n in ("period_s",) + need[:4] + ("k_1_m",))
    w = 2 * np.pi / T
    tn = natural_period(T, table["rao_per_wave_slope"])
    wn = 2 * np.pi / tn
    zeta = decrement / math.sqrt(4 * math.pi**2 + decrement**2)
    extra = 2 * zeta * wn * (inertia + np.interp(tn, T, A)) - np.interp(tn, T, B)
    rao = F / np.abs(C - w**2 * (inertia + A) - 1j * w * (B + max(extra, 0.0)))
    return rao / k


def _choose_damped(theory: dict, decrement) -> None:
    """theory["rao_damped"] and ["damped_decrement"]: theory with the sweep's [report] decrement added as a linear
    damping where the table has the coefficients for it, else the table's own damped column (and its decrement),
    else none."""
    own = theory_with_decrement(theory, float(decrement)) if decrement else None
    if own is not None:
        theory["rao_damped"], theory["damped_decrement"] = own, float(decrement)
    elif "rao_per_wave_slope_damped" in theory:
        theory["rao_damped"] = theory["rao_per_wave_slope_damped"]
        theory["damped_decrement"] = theory["meta"].get("log_decrement", math.nan)


def natural_period(period: np.ndarray, rao: np.ndarray) -> float:
    """The period of the curve's peak, refined by a parabola through the three points about it."""
    k = int(np.argmax(rao))
    if 0 < k < len(rao) - 1:
        t, r = period[k - 1 : k + 2], rao[k - 1 : k + 2]
        a, b, _ = np.polyfit(t, r, 2)
        if a < 0:
            return float(-b / (2 * a))
    return float(period[k])


def sweep_report(folder: str | Path, png: str | Path | None = None, log=print) -> dict:
    """Print the table; for a period sweep with bodies, the RAO figures and plot (FOLDER/roll_rao.png)."""
    folder = Path(folder)
    manifest = read_manifest(folder)
    rows = read_table(folder)
    members = manifest["members"]
    log(f"{folder}: sweep {manifest['name']}, {len(rows)} of {len(members)} members ended "
        f"({sum(1 for r in rows if r['status'] == 'complete')} complete)")
    keys = list(members[0]["values"]) if members else []
    for r in rows:
        log(f"  {int(r['index']):3d} " + ", ".join(f"{k} = {r.get(k)}" for k in keys) + f": {r['status']}"
            + (f" ({r['message'][:120]})" if r["status"] != "complete" else f", {r['wall_time_s']:.1f} s"))
    bodies = sorted({k.split(".")[0] for r in rows for k in r if k.endswith(".roll_per_slope")})
    if PERIOD_KEY in keys and not bodies and any(k.endswith(".H1") for r in rows for k in r):
        from .wave_sweep import wave_sweep_report

        return {"rows": rows, **wave_sweep_report(folder, manifest, rows, _report_section(manifest), png, log)}
    if PERIOD_KEY not in keys or not bodies:
        return {"rows": rows}
    report = _report_section(manifest)
    out = {"rows": rows, "bodies": {}}
    theory = None
    if report.get("theory"):
        theory_path = Path(report["theory"])
        if not theory_path.is_absolute():
            theory_path = Path(manifest["path"]).parent / theory_path
        theory = read_theory(theory_path)
        _choose_damped(theory, report.get("decrement"))
    for body in bodies:
        done = [r for r in rows if r["status"] == "complete" and np.isfinite(float(r.get(f"{body}.roll_per_slope",
                                                                                            math.nan)))]
        if not done:
            continue
        period = np.array([float(r[PERIOD_KEY]) for r in done])
        rao = np.array([float(r[f"{body}.roll_per_slope"]) for r in done])
        # whole periods of each member's steady window (0: none before the beach's reflection; tables written
        # before the column existed count as steady)
        steady = np.array([_value(r.get(f"{body}.steady_periods"), math.inf) for r in done])
        # per unit slope of the incident wave measured in front of the body (gauges there), where the table has it
        measured = np.array([_value(r.get(f"{body}.roll_per_incident_slope")) for r in done])
        order = np.argsort(period)
        period, rao, steady, measured = period[order], rao[order], steady[order], measured[order]
        ok = steady >= MIN_STEADY_PERIODS
        figures = {"period": period, "rao": rao, "steady": ok, "rao_incident": measured,
                   "peak_period": natural_period(period[ok], rao[ok]) if ok.sum() >= 3 else math.nan}
        log(f"  body {body}: roll per unit wave slope kA (first harmonic over k H/2 of the case's wave):")
        if not ok.all():
            log(f"    NOT STEADY (fewer than {MIN_STEADY_PERIODS} whole wave periods before the beach's reflection "
                f"is back at the body; left out of the peak and the averages, drawn hollow): T = "
                + ", ".join(f"{t:g} s ({n:.0f})" for t, n in zip(period[~ok], steady[~ok])))
        lines = [f"    T = {t:.3f} s: {r:.3f}" for t, r in zip(period, rao)]
        if theory is not None:
            th = np.interp(period, theory["period_s"], theory["rao_per_wave_slope"])
            curve = theory.get("rao_damped")
            damped = np.interp(period, theory["period_s"], curve) if curve is not None else None
            tn = natural_period(theory["period_s"], theory["rao_per_wave_slope"])
            figures.update(theory=th, theory_damped=damped, theory_natural_period=tn)
            if curve is not None:
                log(f"    theory with the damping of decrement {theory['damped_decrement']:g}: peak {curve.max():.3f} "
                    f"at {theory['period_s'][int(np.argmax(curve))]:.3f} s; the sweep's (steady) peak is "
                    f"{(rao[ok].max() if ok.any() else math.nan) / curve.max():.2f} x it")
            lines = [f"    T = {t:.3f} s: {r:.3f}; potential theory {a:.3f} ({100 * (r / a - 1):+.0f} %)"
                     + (f", with the damping {d:.3f} ({100 * (r / d - 1):+.0f} %)" if damped is not None
                        else "") for t, r, a, d in zip(period, rao, th, damped if damped is not None else th)]
            off = (np.abs(period / tn - 1) > OFF_RESONANCE) & ok
            if off.any():
                figures["off_resonance_error"] = float(np.mean(rao[off] / th[off] - 1))
            peak = rao[ok].max() if ok.any() else math.nan
            figures["peak_ratio"] = float(peak / theory["rao_per_wave_slope"].max())
            if curve is not None:
                figures["peak_ratio_damped"] = float(peak / curve.max())
                if theory["damped_decrement"] == report.get("decrement"):
                    figures["peak_ratio_own_decrement"] = figures["peak_ratio_damped"]
        for line, n, m in zip(lines, steady, measured):
            log(line + (f" [{n:.0f} steady periods]" if np.isfinite(n) else "")
                + (f"; per unit slope of the incident wave measured in front of it {m:.3f}" if np.isfinite(m) else ""))
        if theory is not None:
            log(f"    potential theory's natural period {figures['theory_natural_period']:.3f} s, the sweep's peak "
                f"at {figures['peak_period']:.3f} s; off resonance (|T/T_n - 1| > {OFF_RESONANCE:g}) the MPS RAO "
                f"is {100 * figures.get('off_resonance_error', math.nan):+.1f} % of theory's on average; at the "
                f"peak {figures['peak_ratio']:.2f} x theory's peak"
                + (f" ({figures['peak_ratio_damped']:.2f} x with the damping)" if damped is not None else ""))
        out["bodies"][body] = figures
    if not out["bodies"]:
        log("  no member has the roll figures (runs too short for a steady window?): no RAO plot")
        return out
    path = Path(png) if png else folder / "roll_rao.png"
    _plot(path, out["bodies"], theory, report)
    log(f"  plot: {path}")
    return out


def _value(value, missing: float = math.nan) -> float:
    """A table's figure; `missing` where the member has none (a missing column, or an empty cell in a table that a
    restarted sweep extended with a newer column)."""
    return missing if value is None or value == "" else float(value)


def _report_section(manifest: dict) -> dict:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    return tomllib.loads(manifest["text"]).get("report", {})


def _plot(path: Path, bodies: dict, theory, report: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.2))
    if theory is not None:
        ax.plot(theory["period_s"], theory["rao_per_wave_slope"], "-", color="0.3", label="potential flow (BEM)")
        if "rao_damped" in theory:
            ax.plot(theory["period_s"], theory["rao_damped"], "--", color="0.5",
                    label=f"potential flow + damping of decrement {theory['damped_decrement']:g}")
    for body, f in bodies.items():
        ok = f["steady"]
        line, = ax.plot(f["period"][ok], f["rao"][ok], "o-", label=f"MPS, {body}")
        if not ok.all():
            ax.plot(f["period"][~ok], f["rao"][~ok], "o", mfc="none", color=line.get_color(),
                    label=f"MPS, {body}: no steady window (beach reflection)")
        seen = ok & np.isfinite(f["rao_incident"])
        if seen.any():
            ax.plot(f["period"][seen], f["rao_incident"][seen], "s--", ms=4,
                    label=f"MPS, {body}, per unit slope of the incident wave measured in front of it")
    tn = report.get("natural_period")
    if tn:
        ax.axvline(tn, color="tab:red", lw=1, ls=":", label=f"roll decay T_d = {tn:.3f} s")
    ax.set_xlabel("wave period T [s]")
    ax.set_ylabel("roll amplitude / (k A)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
