"""The command line: bad input exits with status 2, names the problem and writes nothing."""

import subprocess
import sys

import pytest

from mps_warp.cli import main
from support import MINIMAL


def write(tmp_path, text, name="case.toml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("text,overrides,needle", [
    (MINIMAL + "\n[ppe]\ngama = 0.1\n", [], "did you mean 'gamma'"),
    (MINIMAL.replace("width = 0.2", "width = 0.205"), [], "tank.width = 0.205 m is not a whole multiple"),
    (MINIMAL.replace("x = [0.0, 0.1]", "x = [0.0, 0.3]"), [], "does not fit in the tank"),
    (MINIMAL.replace("x = [0.0, 0.1]", "x = [0.005, 0.1]"), [], "fluid[0].x[0] = 0.005 m is not a whole multiple"),
    (MINIMAL + "\n[[fluid]]\nx = [0.05, 0.15]\ny = [0.0, 0.1]\n", [], "overlaps an earlier [[fluid]] block"),
    (MINIMAL, ["time.dt=0.01"], "time.dt = 0.01 s is above the Courant limit"),
    (MINIMAL, ["physics.viscosity=0.5"], "above the diffusion limit"),
    (MINIMAL, ["mps.neighbour_skin=0.2"], "neighbour_skin = 0.2 l0 is too thin"),
    (MINIMAL, ["time.dt=0.2", "time.adaptive=true"], "longer than time.end"),
])
def test_bad_case_exit_2_and_no_output(tmp_path, capsys, text, overrides, needle):
    out = tmp_path / "out"
    args = ["run", write(tmp_path, text), "--out", str(out), "--no-progress"]
    for o in overrides:
        args += ["--set", o]
    assert main(args) == 2
    assert needle in capsys.readouterr().err
    assert not out.exists()


def test_missing_device(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", write(tmp_path, MINIMAL), "--device", "cuda:7", "--out", str(out)]) == 2
    assert "--device 'cuda:7' is not available" in capsys.readouterr().err
    assert not out.exists()
    assert main(["run", write(tmp_path, MINIMAL), "--device", "gpu", "--out", str(out)]) == 2


def test_out_folder_that_cannot_be_created_is_bad_input(tmp_path):
    """--out through a file: exit 2 and a message naming the folder, no traceback (a subprocess, as a user runs it)."""
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    r = subprocess.run([sys.executable, "-m", "mps_warp", "run", write(tmp_path, MINIMAL), "--out",
                        str(blocker / "run"), "--no-progress"], capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    assert "--out" in r.stderr and "cannot be created" in r.stderr and "Traceback" not in r.stderr


def test_the_first_run_says_it_compiles_kernels(tmp_path, capsys, monkeypatch):
    import mps_warp.io.run as run

    monkeypatch.setattr(run, "kernels_cached", lambda device: False)
    assert main(["run", write(tmp_path, MINIMAL), "--out", str(tmp_path / "out"), "--no-progress",
                 "--set", "time.end=0.002", "--set", "output.vtk=false"]) == 0
    assert "compiling kernels, first run only" in capsys.readouterr().out
    monkeypatch.undo()
    assert run.kernels_cached("cpu")  # this machine has compiled them by now
    assert main(["run", write(tmp_path, MINIMAL), "--out", str(tmp_path / "out"), "--no-progress",
                 "--set", "time.end=0.002", "--set", "output.vtk=false"]) == 0
    assert "compiling kernels" not in capsys.readouterr().out


def test_check_command(tmp_path, capsys):
    assert main(["check", write(tmp_path, MINIMAL)]) == 0
    text = capsys.readouterr().out
    assert "particles (100 fluid" in text and "ok" in text


def test_entry_point_exit_status(tmp_path):
    r = subprocess.run([sys.executable, "-m", "mps_warp", "run", str(tmp_path / "nope.toml")], capture_output=True,
                       text=True)
    assert r.returncode == 2 and "does not exist" in r.stderr


DEEP = MINIMAL.replace("height = 0.2", "height = 0.9").replace("dt = 0.001", "dt = 0.0002").replace("y = [0.0, 0.1]", "y = [0.0, 0.7]")


@pytest.mark.parametrize("overrides,warned", [
    (["mps.re_density=2.1", "mps.re_laplacian=4.0"], True),  # the symmetric gradient, 2.1 / 4.0, 70 spacings deep
    ([], False),  # one radius, the default
    (["mps.re_density=5.0"], False),  # a density radius above the Laplacian's: stable at 225 spacings
    (["mps.gradient=symmetric_relative"], False),
])
def test_deep_water_with_a_small_density_radius_is_warned(tmp_path, capsys, overrides, warned):
    args = ["check", write(tmp_path, DEEP)]
    for o in overrides:
        args += ["--set", o]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert ("70 spacings deep" in out and "blew up" in out) == warned
    shallow = ["check", write(tmp_path, MINIMAL)]
    assert main(shallow) == 0 and "warning" not in capsys.readouterr().out


@pytest.mark.slow
def test_readme_default_case_runs_to_its_end(tmp_path, capsys):
    """README's first command, `mps-warp run cases/dam_break.toml`, runs the default case to its end time (0.5 s;
    test_dam_break stops at T = 2.6, 0.26 s). On 2026-12-16 a step check too strict stopped it at t = 0.266 s, with
    every test passing: this is the test that would have caught it. VTK off (pyvista may be absent; it writes on a
    worker thread anyway)."""
    import h5py

    from support import CASES

    out = tmp_path / "dam_break"
    assert main(["run", f"{CASES}/dam_break.toml", "--out", str(out), "--no-progress", "--set", "output.vtk=false"]) == 0
    with h5py.File(out / "results.h5", "r") as f:
        assert f.attrs["status"] == "complete"
        assert abs(f["steps/time"][-1] - 0.5) < 1e-9
