"""Checkpoint and restart: a run killed with SIGKILL and restarted ends exactly like one run straight through;
the same case twice on the same device gives identical output."""

import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from support import CASES
from mps_warp.cli import main

CASE = os.path.join(CASES, "hydrostatic.toml")
# Reordered every 25 steps, so a checkpoint (every 40) holds a shuffled memory order and the restarted run reorders too.
ARGS = ["--no-progress", "--set", "time.end=0.3", "--set", "output.frame_interval=0.05",
        "--set", "particles.reorder_every=25"]
COMPARED = ("time", "dt", "cg_iterations", "cg_residual", "max_velocity", "surface_count")


def results(folder):
    with h5py.File(folder / "results.h5") as f:
        out = {name: f["steps"][name][:] for name in COMPARED}
        out.update({f"final/{k}": f["final"][k][:] for k in ("x", "v", "p")})
        out["frames"] = f["frames/time"][:]
        out["status"] = f.attrs["status"]
    return out


def assert_identical(a, b):
    assert a["status"] == b["status"] == "complete"
    for key in a:
        if key != "status":
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    folder = tmp_path_factory.mktemp("straight")
    assert main(["run", CASE, "--out", str(folder), *ARGS]) == 0
    return folder


def test_same_case_twice_is_identical(straight, tmp_path):
    assert main(["run", CASE, "--out", str(tmp_path), *ARGS]) == 0
    assert_identical(results(straight), results(tmp_path))


def test_killed_run_restarts_and_finishes_with_nothing_lost(straight, tmp_path):
    pytest.importorskip("pyvista")
    folder = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "mps_warp", "run", CASE, "--out", str(folder), *ARGS,
                             "--checkpoint-every", "40"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    checkpoint = folder / "checkpoint.h5"
    deadline = time.time() + 240
    step = 0
    while time.time() < deadline and proc.poll() is None:
        if checkpoint.exists():
            try:
                with h5py.File(checkpoint, "r", locking=False) as f:
                    step = int(f.attrs["step"])
            except OSError:
                step = 0
            if step >= 120:
                break
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    with h5py.File(folder / "results.h5", "r", locking=False) as f:
        assert f.attrs["status"] == "running"  # killed: it never says complete
    assert main(["run", "--restart", str(folder), "--no-progress"]) == 0
    a, b = results(straight), results(folder)
    assert_identical(a, b)
    assert not checkpoint.exists()
    with h5py.File(folder / "results.h5") as f:
        assert f.attrs["restarted_at_step"] >= 120
    # every frame is there and is the same as in the straight run
    import pyvista as pv

    frames = sorted((folder / "frames").glob("*.vtp"))
    assert len(frames) == len(a["frames"]) == 7
    last_a = pv.read(sorted((straight / "frames").glob("*.vtp"))[-1])
    last_b = pv.read(frames[-1])
    np.testing.assert_array_equal(last_a.points, last_b.points)
    np.testing.assert_array_equal(last_a["pressure"], last_b["pressure"])


def test_restart_needs_a_checkpoint(tmp_path, capsys):
    assert main(["run", "--restart", str(tmp_path)]) == 2
    assert "no checkpoint.h5 there" in capsys.readouterr().err
    assert main(["run", CASE, "--restart", str(tmp_path)]) == 2


def test_same_steps_twice_are_identical_on_every_device(device):
    """Determinism on each device (CUDA included: the dot products and the multigrid sum in a fixed order and
    the kernels gather, no float atomics): 40 steps of a body in still water, twice, bit for bit."""
    from mps_warp.case import load_case
    from mps_warp.physics.solver import Solver

    def run():
        case = load_case(os.path.join(CASES, "roll_decay_coarse.toml"), ["time.end=0.04"])
        s = Solver(case, device)
        rows = [s.step() for _ in range(40)]
        return s.state.to_numpy(), [(r.cg_iterations, r.cg_residual, r.bodies) for r in rows]

    (a, ra), (b, rb) = run(), run()
    for key in ("x", "v", "p", "n", "surface"):
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert ra == rb


def through_checkpoint(folder, case, steps: int):
    """A run of `case` for `steps` steps that writes a checkpoint in `folder`, and a new Solver restarted from it:
    (the restarted solver, the checkpoint's state arrays)."""
    from mps_warp.io.checkpoint import read_checkpoint, write_checkpoint
    from mps_warp.io.output import RunOutput
    from mps_warp.physics.solver import Solver

    first = Solver(case, "cpu")
    out = RunOutput(folder, first, "cpu")
    for _ in range(steps):
        out.record_step(first.step())
    write_checkpoint(folder, first, out, next_frame=1.0)
    out.close("running")
    case2, attrs, state = read_checkpoint(folder)
    second = Solver(case2, "cpu")
    second.load_state_dict(state)
    return second, state


def test_checkpoint_carries_the_kept_multigrid(tmp_path):
    """The multigrid's coarse operators are kept from step to step (ppe.multigrid_every = 7 here) and a checkpoint
    holds them: 12 + 12 steps through a checkpoint written between two coarse builds equal 24 straight, bit for bit
    (without them the restart would build its own at step 13 and differ)."""
    from mps_warp.case import load_case
    from mps_warp.physics.solver import Solver

    case = load_case(CASE, ["output.vtk=false", "ppe.multigrid_every=7"])
    straight = Solver(case, "cpu")
    its = [straight.step().cg_iterations for _ in range(24)]
    assert int(straight.pressure.multigrid.coarse_builds.numpy()[0]) == 4  # steps 1, 8, 15, 22
    second, state = through_checkpoint(tmp_path, case, 12)
    assert set(state["pressure"]) == {"cell_stencil", "cell_wd", "cell_active", "inverse", "since"}
    rest = [second.step().cg_iterations for _ in range(12)]
    assert rest == its[12:]
    for key in ("x", "v", "p"):
        np.testing.assert_array_equal(getattr(second.state, key).numpy(), getattr(straight.state, key).numpy())


def test_checkpoint_carries_the_bodies(tmp_path):
    """A checkpoint holds the bodies' motion (pose, half-step velocity, forces): 30 + 30 steps through a
    checkpoint equal 60 straight, bit for bit, the body's history included."""
    from mps_warp.case import load_case
    from mps_warp.physics.solver import Solver

    case = load_case(os.path.join(CASES, "roll_decay_coarse.toml"), ["output.vtk=false"])
    straight = Solver(case, "cpu")
    rows = [straight.step().bodies for _ in range(60)]
    second, _ = through_checkpoint(tmp_path, case, 30)
    rest = [second.step().bodies for _ in range(30)]
    assert rest == rows[30:]
    for key in ("x", "v", "p"):
        np.testing.assert_array_equal(getattr(second.state, key).numpy(), getattr(straight.state, key).numpy())


@pytest.mark.parametrize("failing", [4, 5])  # between two coarse builds, and at one (builds at steps 1, 5, 9)
def test_a_failed_step_taken_again_is_the_straight_runs_step(failing):
    """A step that fails after its device work is undone by restore_last_good (what run_case does before it writes
    the last good state): taken again, it equals the straight run's step bit for bit, the multigrid's kept coarse
    operators and their build counter included (ppe.multigrid_every = 4)."""
    from mps_warp.case import load_case
    from mps_warp.errors import SimulationError
    from mps_warp.physics.solver import Solver

    case = load_case(os.path.join(CASES, "dam_break.toml"), ["output.vtk=false", "ppe.multigrid_every=4"])
    straight = Solver(case, "cpu")
    for _ in range(failing):
        straight.step()
    s = Solver(case, "cpu")
    for _ in range(failing - 1):
        s.step()
    since = s.pressure.multigrid.since.numpy().copy()

    def fail(dt, values):
        raise SimulationError("a failure after the step's device work", step=s.step_count + 1, time=s.time)

    s._finish = fail
    with pytest.raises(SimulationError):
        s.step()
    del s._finish
    assert s.restore_last_good()
    np.testing.assert_array_equal(s.pressure.multigrid.since.numpy(), since)
    s.step()
    assert s.step_count == failing
    for key in ("x", "v", "p"):
        np.testing.assert_array_equal(getattr(s.state, key).numpy(), getattr(straight.state, key).numpy())
