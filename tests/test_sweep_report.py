"""The sweep's RAO report (analysis/sweep_report.py): theory's damped curve rebuilt from its coefficients, the peak
of a curve, and the report of a period sweep's table against theory (a table written by hand with known values)."""

import json
import os

import numpy as np
import pytest

from mps_warp.analysis.sweep_report import natural_period, read_theory, sweep_report, theory_with_decrement
from mps_warp.io.sweep_table import write_table
from support import REPO

THEORY = os.path.join(REPO, "validation", "data", "roll_rao_bem.csv")



def write_rao_sweep(folder, periods, rao, report: str, steady=None, incident=None) -> None:
    """A period sweep's manifest and table written by hand: one member a period with its roll per unit slope (and
    its steady periods, when given); `report`: the [report] section's lines before its theory."""
    text = ('[sweep]\nname = "t"\nbase = "x.toml"\n[vary]\n'
            f'"wavemaker.period" = [{", ".join(map(str, periods))}]\n[report]\n{report}theory = "{THEORY}"\n')
    members = [{"index": k, "values": {"wavemaker.period": t}, "folder": f"{k:03d}", "overrides": [],
                "end_time": 8.0} for k, t in enumerate(periods)]
    (folder / "sweep.json").write_text(json.dumps({"name": "t", "path": str(folder / "s.toml"), "text": text,
                                                   "members": members, "options": {}}))
    rows = {k: {"index": k, "folder": f"members/{k:03d}", "wavemaker.period": t, "status": "complete",
                "message": "", "wall_time_s": 1.0, "box.roll_per_slope": r}
            for k, (t, r) in enumerate(zip(periods, rao))}
    for k, n in enumerate(steady or []):
        if n is not None:  # None: a row written before the column existed (a restarted sweep's kept member)
            rows[k]["box.steady_periods"] = n
    for k, m in enumerate(incident or []):
        rows[k]["box.roll_per_incident_slope"] = m
    write_table(folder, ["wavemaker.period"], rows)

def test_theory_with_a_decrement_is_the_tables_damped_curve():
    """The table's damped column was written with the damping of decrement 0.32 (validation/roll_rao_bem.py):
    rebuilding it from A44, B44, F4, C44 and the inertia gives the same curve."""
    table = read_theory(THEORY)
    assert table["meta"]["log_decrement"] == 0.32
    rebuilt = theory_with_decrement(table, 0.32)
    np.testing.assert_allclose(rebuilt, table["rao_per_wave_slope_damped"], rtol=0.01)
    assert theory_with_decrement(table, 0.0).max() == pytest.approx(table["rao_per_wave_slope"].max(), rel=0.01)


def test_the_peak_of_a_sampled_curve():
    t = np.linspace(0.5, 1.5, 41)
    assert natural_period(t, 1.0 / ((t - 0.93) ** 2 + 0.01)) == pytest.approx(0.93, abs=0.005)


def test_a_period_sweeps_report_against_theory(tmp_path, capsys):
    """Members on theory's curve at 0.6 s, 20 % above it at 0.8 s (within 15 % of the natural period) and 10 % above
    at 1.2 s: the report says so."""
    table = read_theory(THEORY)
    periods = [0.6, 0.8, 1.2]
    exact = np.interp(periods, table["period_s"], table["rao_per_wave_slope"])
    measured = exact * np.array([1.0, 1.2, 1.1])
    write_rao_sweep(tmp_path, periods, measured, "natural_period = 0.957\ndecrement = 0.32\n")
    out = sweep_report(tmp_path)
    f = out["bodies"]["box"]
    np.testing.assert_allclose(f["rao"], measured)
    assert f["off_resonance_error"] == pytest.approx(0.05, rel=1e-6)  # 0.6 and 1.2 s: (0 + 10 %) / 2
    assert f["peak_ratio_own_decrement"] == pytest.approx(measured.max() / theory_with_decrement(table, 0.32).max())
    text = capsys.readouterr().out
    assert "T = 0.800 s" in text and "(+20 %)" in text
    assert (tmp_path / "roll_rao.png").stat().st_size > 10_000



def test_members_without_a_steady_window_are_flagged_and_left_out(tmp_path, capsys):
    """Four members; the 1.2 and 1.4 s ones had no two whole periods before the beach's reflection (steady_periods
    0 and 1): the report names them, and the peak and the off-resonance average come from the other two."""
    table = read_theory(THEORY)
    periods = [0.6, 0.9, 1.2, 1.4]
    exact = np.interp(periods, table["period_s"], table["rao_per_wave_slope"])
    measured = exact * np.array([1.1, 0.5, 3.0, 0.2])  # the unsteady two far off
    steady = [6.0, 2.0, 0.0, 1.0]
    write_rao_sweep(tmp_path, periods, measured, "natural_period = 0.93\n", steady)
    f = sweep_report(tmp_path)["bodies"]["box"]
    assert list(f["steady"]) == [True, True, False, False]
    assert f["off_resonance_error"] == pytest.approx(0.1, rel=1e-6)  # 0.6 s only (0.9 s is near resonance)
    assert f["peak_ratio"] == pytest.approx(measured[:2].max() / table["rao_per_wave_slope"].max())
    said = capsys.readouterr().out
    assert "NOT STEADY" in said and "1.2 s (0)" in said and "1.4 s (1)" in said

def test_a_wave_period_sweeps_report_against_linear_theory(tmp_path, monkeypatch, capsys):
    """Two members of the coarse tank with its seven gauges, exact linear waves written by hand: at 0.8 s the
    incident wave alone, 2 % low (before the reflection: every gauge's window); at 1.4 s the incident wave 4 % low
    and a reflected one of 0.3 of it from the start of the record (the separation's window). The report states the
    heights, the incident wave and the reflection, and the verdict against issue 24's goals (3 %: not met)."""
    from mps_warp.analysis import wave_sweep
    from mps_warp import load_case, override
    from mps_warp.io.results import Results
    from mps_warp.physics.wavemaker import regular_wave

    base = load_case(os.path.join(REPO, "cases", "wave_tank_coarse.toml"))
    specs = {0: (0.8, 0.98, 0.0, 10.0), 1: (1.4, 0.96, 0.3, 10.0)}
    fake = {}
    for k, (period, gain, kr, end) in specs.items():
        case = override(base, {"wavemaker.period": period, "time.end": end})
        wave = regular_wave(case)
        t = np.arange(0.0, end, 2e-3)
        gauges = {}
        for g in case.gauge:
            eta = gain * wave.elevation(g.x, t) + kr * gain * 0.5 * wave.height * np.cos(-wave.k * g.x - wave.omega * t)
            gauges[g.name] = (g.x, eta)
        fake[f"members/{k:03d}"] = Results(tmp_path, case, "complete", "", {}, {}, t, gauges)
    monkeypatch.setattr(wave_sweep, "read_results", lambda folder: fake[f"{folder.parent.name}/{folder.name}"])
    text = ('[sweep]\nname = "w"\nbase = "x.toml"\n[vary]\n"wavemaker.period" = [0.8, 1.4]\n'
            '[report]\ngauges_from = 1.0\ngauges_to = 2.5\n')
    members = [{"index": k, "values": {"wavemaker.period": specs[k][0]}, "folder": f"{k:03d}", "overrides": [],
                "end_time": 10.0} for k in specs]
    (tmp_path / "sweep.json").write_text(json.dumps({"name": "w", "path": str(tmp_path / "s.toml"), "text": text,
                                                     "members": members, "options": {}}))
    rows = {k: {"index": k, "folder": f"members/{k:03d}", "wavemaker.period": specs[k][0], "status": "complete",
                "message": "", "wall_time_s": 1.0, "x1.00.H1": 0.0} for k in specs}
    write_table(tmp_path, ["wavemaker.period"], rows)
    out = sweep_report(tmp_path)
    short, long = out["members"]
    assert len(short["gauges"]) == 7
    for g in short["gauges"]:
        assert g["incident_over_H"] == pytest.approx(0.98, rel=2e-3) and g["T_over_T"] == pytest.approx(1.0, abs=2e-3)
    for g in short["gauges"][:-1]:  # 1-2.25 m have a window before the reflection at 0.8 s
        assert g["H1_over_H"] == pytest.approx(0.98, rel=2e-3)
    assert short["incident"].incident_height / short["height"] == pytest.approx(0.98, rel=2e-3)
    assert short["reflection"] is None  # 10 s is too short for a steady reflected wave at 0.8 s
    assert all(not np.isfinite(g["H1_over_H"]) for g in long["gauges"][-3:])  # at 1.4 s the reflection is early
    for g in long["gauges"]:  # the local separation takes the reflection out
        assert g["incident_over_H"] == pytest.approx(0.96, rel=2e-3)
    assert long["incident"].incident_height / long["height"] == pytest.approx(0.96, rel=2e-3)
    assert long["reflection"].reflection == pytest.approx(0.3, abs=2e-3)
    assert out["worst_height_error"] == pytest.approx(0.04, abs=0.002)
    said = capsys.readouterr().out
    assert "goal 3 %: NOT met" in said and "reflection 0.300" in said
    rows = (tmp_path / "wave_periods.csv").read_text().splitlines()
    assert rows[0].startswith("period_s,height_m,gauge") and len(rows) == 1 + 2 * (7 + 1)
    assert (tmp_path / "wave_periods.png").stat().st_size > 10_000



def test_rows_written_before_the_steady_column_count_as_steady(tmp_path):
    """A restarted sweep keeps its done members' rows, which may lack box.steady_periods while new rows have it:
    the table then holds empty cells there, and those members count as steady."""
    table = read_theory(THEORY)
    periods = [0.6, 0.8, 1.2]
    measured = np.interp(periods, table["period_s"], table["rao_per_wave_slope"])
    write_rao_sweep(tmp_path, periods, measured, "natural_period = 0.93\n", [None, 3.0, 0.0], [None, 2.5, 1.0])
    f = sweep_report(tmp_path)["bodies"]["box"]
    assert list(f["steady"]) == [True, True, False]
    assert np.isnan(f["rao_incident"][0]) and list(f["rao_incident"][1:]) == [2.5, 1.0]  # where the table has it


def test_roll_per_slope_of_the_incident_wave_measured_in_front_of_the_body(tmp_path):
    """The rolling box's three gauges between the paddle and the box, their series written by hand: an incident wave
    of 0.7 of theory's height and a reflected one of 0.5 of it (the paddle-box cavity), and a roll of 5 deg at the
    wave's frequency. The headline separates the incident wave over the body's window and divides the roll by it."""
    from mps_warp import load_case
    from mps_warp.analysis.figures import headline
    from mps_warp.io.results import Results
    from mps_warp.physics.wavemaker import regular_wave

    case = load_case(os.path.join(REPO, "cases", "rolling_box.toml"), ["time.end=10.0"])
    assert sorted(g.x for g in case.gauge) == [0.5, 0.65, 0.8]
    wave = regular_wave(case)
    t = np.arange(0.0, 10.0, 2e-3)
    a_i, a_r = 0.7 * 0.5 * wave.height, 0.5 * 0.7 * 0.5 * wave.height
    gauges = {g.name: (g.x, a_i * np.cos(wave.k * g.x - wave.omega * t)
                       + a_r * np.cos(-wave.k * g.x - wave.omega * t + 0.8)) for g in case.gauge}
    roll = np.radians(5.0) * np.cos(wave.omega * t + 0.3)
    bodies = {"box": {"time": t, "angle": roll, "torque_pressure": 2.0 * np.sin(wave.omega * t),
                      "x": np.full(len(t), 1.2)}}
    r = Results(tmp_path, case, "complete", "", {}, {"time": t, "cg_iterations": np.ones(len(t))}, t, gauges, bodies)
    out = headline(r)
    assert out["box.incident_H1"] == pytest.approx(0.7 * wave.height, rel=2e-3)
    assert out["box.roll_per_incident_slope"] == pytest.approx(np.radians(5.0) / (wave.k * a_i), rel=3e-3)
    assert out["box.roll_per_slope"] == pytest.approx(0.7 * out["box.roll_per_incident_slope"], rel=3e-3)
    one = Results(tmp_path, case, "complete", "", {}, r.steps, t, {"x0.80": gauges["x0.80"]}, bodies)
    assert np.isnan(headline(one)["box.roll_per_incident_slope"])  # one gauge in front: no separation
