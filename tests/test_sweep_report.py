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
    text = ('[sweep]\nname = "t"\nbase = "x.toml"\n[vary]\n"wavemaker.period" = [0.6, 0.8, 1.2]\n'
            f'[report]\nnatural_period = 0.957\ndecrement = 0.32\ntheory = "{THEORY}"\n')
    members = [{"index": k, "values": {"wavemaker.period": t}, "folder": f"{k:03d}", "overrides": [],
                "end_time": 8.0} for k, t in enumerate(periods)]
    (tmp_path / "sweep.json").write_text(json.dumps({"name": "t", "path": str(tmp_path / "s.toml"), "text": text,
                                                     "members": members, "options": {}}))
    rows = {k: {"index": k, "folder": f"members/{k:03d}", "wavemaker.period": t, "status": "complete",
                "message": "", "wall_time_s": 1.0, "box.roll_per_slope": r}
            for k, (t, r) in enumerate(zip(periods, measured))}
    write_table(tmp_path, ["wavemaker.period"], rows)
    out = sweep_report(tmp_path)
    f = out["bodies"]["box"]
    np.testing.assert_allclose(f["rao"], measured)
    assert f["off_resonance_error"] == pytest.approx(0.05, rel=1e-6)  # 0.6 and 1.2 s: (0 + 10 %) / 2
    assert f["peak_ratio_own_decrement"] == pytest.approx(measured.max() / theory_with_decrement(table, 0.32).max())
    text = capsys.readouterr().out
    assert "T = 0.800 s" in text and "(+20 %)" in text
    assert (tmp_path / "roll_rao.png").stat().st_size > 10_000
