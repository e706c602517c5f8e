"""`mps-warp compare`: two runs' gauge and body histories, first harmonics within bounds (mps_warp/compare.py)."""

import math

import h5py
import numpy as np
import pytest

from mps_warp.case import load_case
from mps_warp.cli import main
from mps_warp.analysis.compare import EXIT_DIFFERENT, compare
from mps_warp.io.results import read_results
from mps_warp.physics.wavemaker import regular_wave

CASE = load_case("cases/rolling_box.toml")
WAVE = regular_wave(CASE)


def write_run(folder, gain=1.0, delay=0.0, roll_gain=1.0, end=6.0, noise=0.0, gauge=("x1.00", 1.0)):
    """A results.h5 with the layout of docs/output.md: one gauge and one body's roll, a regular wave at the case's
    frequency, scaled by `gain` and delayed by `delay` seconds."""
    folder.mkdir()
    t = np.arange(0.0, end, 0.004)
    rng = np.random.default_rng(1)
    eta = gain * 0.5 * WAVE.height * np.cos(WAVE.omega * (t - delay)) + noise * rng.normal(size=t.size)
    angle = roll_gain * math.radians(4.0) * np.sin(WAVE.omega * (t - delay))
    with h5py.File(folder / "results.h5", "w") as f:
        f["case/resolved"] = CASE.to_json()
        f.attrs["status"] = "complete"
        f["gauges/time"] = t
        name, x = gauge
        f[f"gauges/{name}"] = eta.astype(np.float32)
        if x is not None:
            f[f"gauges/{name}"].attrs["x"] = x
        f["bodies/box/time"] = t
        f["bodies/box/angle"] = angle
    return folder


def test_identical_runs_agree_exactly(tmp_path):
    a = write_run(tmp_path / "a")
    agree, rows = compare(a, a, log=lambda *_: None)
    assert agree and len(rows) == 2
    for r in rows:
        assert r.amplitude_ratio == pytest.approx(1.0, abs=1e-12) and abs(r.phase) < 1e-9 and r.rms < 1e-9


def test_gain_and_delay_are_measured(tmp_path):
    a = write_run(tmp_path / "a")
    b = write_run(tmp_path / "b", gain=1.03, delay=0.01, noise=1e-4)
    agree, rows = compare(a, b, log=lambda *_: None)
    gauge = next(r for r in rows if r.name.startswith("gauge"))
    body = next(r for r in rows if r.name.startswith("body"))
    lag = math.degrees(WAVE.omega * 0.01)  # 4.5 deg behind
    assert gauge.amplitude_ratio == pytest.approx(1.03, abs=2e-3)
    assert gauge.phase == pytest.approx(lag, abs=0.2) and body.phase == pytest.approx(lag, abs=0.2)
    assert body.amplitude_ratio == pytest.approx(1.0, abs=1e-9)
    assert gauge.amplitude_a == pytest.approx(0.5 * WAVE.height, rel=1e-3)
    assert agree  # within the default bounds (5 %, 10 deg)


def test_the_cli_exits_4_when_runs_differ(tmp_path, capsys):
    a = write_run(tmp_path / "a")
    b = write_run(tmp_path / "b", roll_gain=1.08)  # the roll 8 % larger: beyond the 5 % bound
    assert main(["compare", str(a), str(b)]) == EXIT_DIFFERENT
    out = capsys.readouterr().out
    assert "DIFFERENT" in out and "body box angle" in out
    assert main(["compare", str(a), str(b), "--amplitude", "0.1"]) == 0
    c = write_run(tmp_path / "c", delay=0.05)  # 22.5 deg late
    assert main(["compare", str(a), str(c)]) == EXIT_DIFFERENT


def test_runs_without_common_series_are_bad_input(tmp_path, capsys):
    a = write_run(tmp_path / "a")
    assert main(["compare", str(a), str(tmp_path / "missing")]) == 2
    assert "holds no results.h5" in capsys.readouterr().err


def test_a_gauge_without_its_position_takes_the_cases(tmp_path, capsys):
    """Files written before gauges carried the attribute x: the position comes from the run's case by the gauge's
    name; a gauge the case does not name is bad input (exit 2, the dataset named), not a traceback."""
    name = CASE.gauge[0].name or "g0"
    old = write_run(tmp_path / "old", gauge=(name, None))
    assert read_results(old).gauges[name][0] == CASE.gauge[0].x
    new = write_run(tmp_path / "new", gauge=(name, CASE.gauge[0].x))
    agree, _ = compare(old, new, log=lambda *_: None)
    assert agree
    unknown = write_run(tmp_path / "unknown", gauge=("elsewhere", None))
    assert main(["compare", str(unknown), str(new)]) == 2
    assert "gauges/elsewhere has no position" in capsys.readouterr().err
