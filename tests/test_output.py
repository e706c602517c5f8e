"""Run output: VTK frames with their arrays, a .pvd series, results.h5 with its documented layout."""

import json
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest

from mps_warp.cli import main
from support import MINIMAL

RUN = MINIMAL.replace("end = 0.1\ndt = 0.001", "end = 0.02\ndt = 0.001\nvelocity_scale = 1.0") + """
[output]
frame_interval = 0.01
"""

def run(tmp_path, text, *extra):
    case = tmp_path / "case.toml"
    case.write_text(text)
    out = tmp_path / "out"
    code = main(["run", str(case), "--out", str(out), "--no-progress", *extra])
    return code, out


def test_frames_and_results(tmp_path):
    pv = pytest.importorskip("pyvista")
    code, out = run(tmp_path, RUN, "--set", "particles.reorder_every=7")  # the last frame is reordered
    assert code == 0
    frames = sorted((out / "frames").glob("*.vtp"))
    assert [f.name for f in frames] == ["frame_00000.vtp", "frame_00001.vtp", "frame_00002.vtp"]
    mesh = pv.read(frames[-1])
    for name in ("pressure", "velocity", "number_density", "surface", "kind", "id"):
        assert name in mesh.point_data
    ids = mesh["id"]
    assert not np.array_equal(ids, np.arange(mesh.n_points)) and np.array_equal(np.sort(ids), np.arange(mesh.n_points))
    assert mesh.n_points == mesh.point_data["kind"].shape[0] and set(np.unique(mesh["kind"])) == {0, 1, 2}
    assert mesh["velocity"].shape == (mesh.n_points, 3) and mesh.n_cells == mesh.n_points  # vertices
    series = ET.parse(out / "frames.pvd").getroot().find("Collection")
    assert [d.get("file") for d in series] == [f"frames/{f.name}" for f in frames]
    assert [float(d.get("timestep")) for d in series] == pytest.approx([0.0, 0.01, 0.02])
    with h5py.File(out / "results.h5") as f:
        assert f.attrs["status"] == "complete" and f.attrs["device"] == "cpu"
        assert f.attrs["warp_version"] and f.attrs["mps_warp_version"]
        assert "[particles]" in f["case/text"][()].decode()
        assert json.loads(f["case/resolved"][()])["ppe"]["gamma"] == 0.01
        steps = f["steps"]
        assert steps["time"].shape == (20,) and steps["time"][-1] == pytest.approx(0.02)
        for name in ("dt", "cg_iterations", "cg_residual", "max_velocity", "surface_count", "wall_time"):
            assert steps[name].shape == (20,)
        assert (steps["cg_residual"][:] <= 1e-6).all() and (steps["cg_iterations"][:] > 0).all()
        assert list(f["frames/step"][:]) == [0, 10, 20]
        assert f["particles/kind"].shape == (f.attrs["particle_count"],)
        # `id` maps the frame's points to the particles/ rows: the kinds agree, and so do the end's fields
        assert np.array_equal(f["particles/kind"][:][ids], mesh["kind"])
        assert np.array_equal(f["final/id"][:], ids) and np.allclose(f["final/x"][:], mesh.points)
        assert f.attrs["particle_steps_per_second"] > 0


def test_rerun_replaces_old_output(tmp_path):
    pytest.importorskip("pyvista")
    code, out = run(tmp_path, RUN)
    (out / "frames" / "frame_00099.vtp").write_text("stale")
    code, out = run(tmp_path, RUN, "--set", "time.end=0.01")
    assert code == 0 and len(list((out / "frames").glob("*.vtp"))) == 2


def test_failed_run_is_marked_failed_and_keeps_what_was_written(tmp_path, capsys):
    code, out = run(tmp_path, RUN, "--set", "ppe.max_iterations=2", "--set", "ppe.tolerance=1e-12",
                    "--set", "output.vtk=false")
    assert code == 3
    err = capsys.readouterr().err
    assert "step 1, t = 0.001 s: the pressure solve did not converge" in err
    assert "the last good state (step 0, t = 0 s) is in" in err
    with h5py.File(out / "results.h5") as f:
        assert f.attrs["status"] == "failed" and "did not converge" in f.attrs["message"]
        assert list(f["frames/time"][:]) == [0.0]
    with h5py.File(out / "checkpoint.h5") as f:  # the state before the failed step, ready for --restart
        assert f.attrs["step"] == 0 and f.attrs["time"] == 0.0
        np.testing.assert_array_equal(f["state/particles/v"][:], 0.0)


def test_a_frame_that_cannot_be_written_fails_the_run(tmp_path, monkeypatch, capsys):
    """Frames are written on a worker thread: its error still stops the run with a message and exit status, and
    the frames written before it stay listed in the series."""
    pytest.importorskip("pyvista")
    from mps_warp.io.output import RunOutput

    real = RunOutput._write_vtp

    def fail_third(self, path, fields):
        if path.name == "frame_00002.vtp":
            raise OSError("disk full (simulated)")
        real(self, path, fields)

    monkeypatch.setattr(RunOutput, "_write_vtp", fail_third)
    code, out = run(tmp_path, RUN)
    assert code != 0
    assert "disk full (simulated)" in capsys.readouterr().err
    with h5py.File(out / "results.h5") as f:
        assert f.attrs["status"] == "failed" and "disk full" in f.attrs["message"]
        assert list(f["frames/step"][:]) == [0, 10]  # the failed frame is not listed
    series = ET.parse(out / "frames.pvd").getroot().find("Collection")
    assert [d.get("file") for d in series] == ["frames/frame_00000.vtp", "frames/frame_00001.vtp"]
    assert not (out / "frames" / "frame_00002.vtp").exists()
    with h5py.File(out / "checkpoint.h5") as f:  # a restart would list only the frames on disk
        assert [name for _, name in json.loads(f["history"].attrs["frames"])] == [d.get("file") for d in series]


def test_frames_hold_the_state_of_their_time(tmp_path, monkeypatch):
    """The writer thread gets copies: a slow writer still writes each frame's own positions (on the CPU the
    solver's arrays are what to_numpy views)."""
    pv = pytest.importorskip("pyvista")
    import time as _time
    from mps_warp.io.output import RunOutput

    real = RunOutput._write_vtp

    def slow(self, path, fields):
        _time.sleep(0.3)
        real(self, path, fields)

    monkeypatch.setattr(RunOutput, "_write_vtp", slow)
    code, out = run(tmp_path, RUN, "--set", "output.frame_interval=0.005")
    assert code == 0
    with h5py.File(out / "results.h5") as f:
        initial, final = f["particles/initial_position"][:], f["final/x"][:]
    first, last = pv.read(out / "frames" / "frame_00000.vtp"), pv.read(out / "frames" / "frame_00004.vtp")
    np.testing.assert_array_equal(first.points, initial)  # written while the run went on, yet the state at t = 0
    np.testing.assert_array_equal(last.points, final)
    assert not np.array_equal(initial, final)
