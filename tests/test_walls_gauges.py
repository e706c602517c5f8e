"""Moving walls follow the paddle formula; gauges read the water level; a wave tank's step assembles them."""

import numpy as np
import pytest

from mps_warp.case import parse_case
from mps_warp.scene.particles import PISTON, WALL, build_particles
from mps_warp.physics.solver import Solver

TANK = """
[particles]
spacing = 0.02
[time]
end = 0.2
dt = 0.001
velocity_scale = 1.0
[tank]
width = 1.6
height = 0.4
[beach]
enabled = true
toe = 1.0
slope = 0.5
[wavemaker]
kind = "regular"
height = 0.02
period = 1.0
ramp_periods = 0.5
[[fluid]]
x = [0.0, 1.6]
y = [0.0, 0.24]
[[gauge]]
x = 0.5
name = "mid"
"""


def test_beach_and_paddle_geometry():
    p = build_particles(parse_case(TANK))
    x, kind, group = p.x, p.kind, p.group
    fluid = kind == 0
    # no water inside the beach: every fluid particle is above the slope y = 0.5 (x - 1.0)
    assert np.all(x[fluid, 1] > 0.5 * (x[fluid, 0] - 1.0) - 1e-9)
    # the water reaches up the beach: the top row (y = 0.23) ends at the last site above the slope, x <= 1.46
    assert x[fluid, 0].max() == pytest.approx(1.45, abs=1e-6)
    # the paddle: the left wall above the bottom, wall layer at x = -l0/2
    paddle = group == PISTON
    assert paddle.any() and np.all(x[paddle, 0] < 0) and np.all(x[paddle, 1] > 0)
    face = paddle & (kind == WALL) & (x[:, 1] < 0.3)  # below the wall cap at the top of the paddle
    assert face.sum() == 15 and np.all(x[face, 0] == pytest.approx(-0.01))
    assert np.all(p.parent[paddle] >= 0) and np.all(group[p.parent[paddle]] == PISTON)


def test_paddle_follows_the_formula_and_gauge_sees_still_water(device):
    s = Solver(parse_case(TANK), device)
    assert s.stage_names[0] == "walls" and s.stage_names[-1] == "gauges"
    paddle = s.particles.group == PISTON
    x_rest = s.particles.x[paddle, 0]
    for _ in range(20):
        info = s.step()
    t = s.time
    wave = s.walls.motion.wave
    x = s.state.x.numpy()[paddle, 0]
    v = s.state.v.numpy()[paddle, 0]
    np.testing.assert_allclose(x - x_rest, wave.position(t), atol=1e-6)
    np.testing.assert_allclose(v, wave.velocity(t), rtol=1e-5)
    assert info.paddle == pytest.approx(float(wave.position(t)))
    # the gauge reads the still-water level to within the first step's small disturbance
    assert len(info.gauges) == 1 and abs(info.gauges[0]) < 0.25 * s.case.spacing


def test_gauge_outside_the_tank_is_refused():
    from mps_warp import CaseError
    with pytest.raises(CaseError, match=r"gauge\[0\].x = 2 m is outside the tank"):
        Solver(parse_case(TANK.replace("x = 0.5\n", "x = 2.0\n")), "cpu")


def test_gauge_over_the_dry_beach_is_refused():
    """cases/wave_tank_short.toml: the beach reaches the still-water level at 2.2 + 0.3 / 0.4 = 2.95 m."""
    import os
    from mps_warp import CaseError
    from support import CASES
    text = open(os.path.join(CASES, "wave_tank_short.toml")).read().replace("x = 1.04", "x = 3.2")
    with pytest.raises(CaseError, match=r"gauge\[1\].x = 3.2 m has no water under it at the start; the water spans"):
        Solver(parse_case(text), "cpu")


def test_wave_tank_case_runs_its_pipeline(tmp_path):
    """The shipped CPU wave tank, for a few steps through the CLI: paddle, beach and gauges in results.h5."""
    import os

    import h5py

    from support import CASES
    from mps_warp.cli import main

    out = tmp_path / "wt"
    code = main(["run", os.path.join(CASES, "wave_tank_coarse.toml"), "--out", str(out), "--no-progress",
                 "--set", "time.end=0.042", "--set", "output.vtk=false"])  # 30 steps of 1.4 ms
    assert code == 0
    with h5py.File(out / "results.h5") as f:
        assert f.attrs["status"] == "complete"
        assert "walls" in f.attrs["stages"] and "gauges" in f.attrs["stages"]
        t = f["gauges/time"][:]
        assert len(t) == 30 and set(f["gauges"]) == {"time"} | {f"x{x:.2f}" for x in np.arange(1.0, 2.51, 0.25)}
        assert np.all(np.abs(f["gauges/x1.00"][:]) < 0.5 * 0.02)  # still water at 1 m so early
        from mps_warp.physics.waves import PistonWave
        wave = PistonWave(0.029, 0.8, 0.9, 9.81, 1.0)  # the case ramps over one period
        np.testing.assert_allclose(f["steps/paddle"][:], wave.position(f["steps/time"][:]), atol=1e-9)


def test_paddle_series_from_a_file_follows_its_rows(tmp_path, device):
    """wavemaker.kind = "series": the paddle follows a (t, X) file, here the regular wave's own formula sampled
    at 200 rows per second, so the spline must reproduce the formula (to 1e-6 of the stroke) and the walls move."""
    regular = parse_case(TANK)
    wave = Solver(regular, "cpu").walls.motion.wave
    t = np.linspace(0.0, 1.2, 241)
    rows = "\n".join(f"{a:.6f}, {b:.9e}" for a, b in zip(t, wave.position(t)))
    (tmp_path / "paddle.csv").write_text("t, X\n" + rows + "\n")
    text = TANK.replace('kind = "regular"', 'kind = "series"\nseries = "paddle.csv"')
    (tmp_path / "tank.toml").write_text(text)
    from mps_warp.case import load_case

    s = Solver(load_case(tmp_path / "tank.toml"), device)
    paddle = s.particles.group == PISTON
    x_rest = s.particles.x[paddle, 0]
    for _ in range(30):
        s.step()
    x = s.state.x.numpy()[paddle, 0]
    np.testing.assert_allclose(x - x_rest, wave.position(s.time), atol=1e-6 * wave.stroke + 1e-7)
    assert s.walls.motion.velocity(s.time) == pytest.approx(float(wave.velocity(s.time)), rel=1e-3)
    # the multigrid's grid reaches behind the paddle as far as the series goes (a few spacings), not the domain's
    # margin of two tank widths
    assert s.walls.motion.reach() == pytest.approx(-wave.position(t).min(), rel=1e-3)
    assert s.pressure.multigrid.lower[0] > -0.2 > s.particles.lower[0]


def test_paddle_series_file_errors(tmp_path):
    from mps_warp.case import load_case
    from mps_warp.errors import CaseError

    text = TANK.replace('kind = "regular"', 'kind = "series"\nseries = "paddle.csv"')
    (tmp_path / "tank.toml").write_text(text)
    for content, message in [(None, "cannot be read"), ("t, X\n", "holds no"), ("0 0\n1 x\n", "line 2"),
                             ("0 0\n1 1\n0.5 2\n3 0\n", "increasing")]:
        if content is not None:
            (tmp_path / "paddle.csv").write_text(content)
        with pytest.raises(CaseError, match=message):
            Solver(load_case(tmp_path / "tank.toml"), "cpu")


def test_report_skips_gauges_without_a_steady_window(tmp_path):
    """A run too short for any gauge's steady window: `mps-warp report` says so per gauge, still plots, and exits 0."""
    import os

    from support import CASES
    from mps_warp.cli import main
    from mps_warp.analysis.report import report

    out = tmp_path / "wt"
    assert main(["run", os.path.join(CASES, "wave_tank_short.toml"), "--out", str(out), "--no-progress",
                 "--set", "time.end=0.02", "--set", "output.vtk=false"]) == 0
    lines = []
    assert report(out, log=lines.append) == []
    assert sum("not analysed" in line for line in lines) == 2
    assert (out / "gauges.png").exists()
