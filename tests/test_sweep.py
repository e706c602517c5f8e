"""Sweeps (mps_warp/sweep.py): a 3-member sweep gives each member its solo run's results bit for bit (run one after
another and three at once), a member that blows up is recorded and the others finish, a sweep killed with SIGKILL
resumes and loses nothing, bad input exits 2 before anything is written, the Dask path runs on a LocalCluster of CPU
workers and a worker killed mid-member is replaced and its member continued from its checkpoint."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from mps_warp.cli import main
from mps_warp.io.sweep_table import read_table
from support import CASES

# The dam break, short: three members that differ in their viscosity (a key that changes every step's numbers).
SWEEP = f"""
[sweep]
name = "mini"
base = "{CASES}/dam_break.toml"
[set]
"time.end" = 0.03
"output.vtk" = false
[vary]
"physics.viscosity" = [1.0e-6, 1.0e-4, 1.0e-3]
[run]
checkpoint_every = 10
"""
HISTORIES = ("steps/time", "steps/dt", "steps/cg_iterations", "steps/cg_residual", "steps/max_velocity",
             "final/x", "final/v", "final/p")


def write(tmp_path, text, name="sweep.toml") -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def assert_same_results(a: Path, b: Path) -> None:
    with h5py.File(a / "results.h5") as fa, h5py.File(b / "results.h5") as fb:
        assert fa.attrs["status"] == fb.attrs["status"] == "complete"
        for name in HISTORIES:
            np.testing.assert_array_equal(fa[name][:], fb[name][:], err_msg=f"{a.name}: {name}")


@pytest.fixture(scope="module")
def solo(tmp_path_factory):
    """Each member's case run alone with `mps-warp run` (its --set values as the sweep gives them)."""
    base = tmp_path_factory.mktemp("solo")
    folders = []
    for k, nu in enumerate(["1.0e-6", "1.0e-4", "1.0e-3"]):
        out = base / f"m{k}"
        assert main(["run", f"{CASES}/dam_break.toml", "--out", str(out), "--no-progress", "--set", "time.end=0.03",
                     "--set", "output.vtk=false", "--set", f"physics.viscosity={nu}"]) == 0
        folders.append(out)
    return folders


@pytest.mark.parametrize("parallel", [1, 3])
def test_members_are_their_solo_runs(tmp_path, solo, parallel):
    out = tmp_path / "sweep"
    assert main(["sweep", write(tmp_path, SWEEP), "--out", str(out), "--no-progress", "--parallel", str(parallel)]) == 0
    rows = read_table(out)
    assert [r["status"] for r in rows] == ["complete"] * 3
    assert [r["physics.viscosity"] for r in rows] == [1e-6, 1e-4, 1e-3]
    for row, alone in zip(rows, solo):
        assert_same_results(out / row["folder"], alone)
        assert row["steps"] > 0 and row["wall_time_s"] > 0 and row["cg_iterations"] > 0


def test_a_member_that_blows_up_is_recorded_and_the_others_finish(tmp_path, capsys):
    text = SWEEP.replace('"physics.viscosity" = [1.0e-6, 1.0e-4, 1.0e-3]',
                         '"ppe.max_iterations" = [2000, 1, 2000]').replace('"time.end" = 0.03',
                                                                           '"time.end" = 0.03\n"ppe.tolerance" = 1e-9')
    out = tmp_path / "sweep"
    assert main(["sweep", write(tmp_path, text), "--out", str(out), "--no-progress"]) == 3
    rows = read_table(out)
    assert [r["status"] for r in rows] == ["complete", "failed", "complete"]
    assert "did not converge" in rows[1]["message"]
    with h5py.File(out / rows[1]["folder"] / "results.h5") as f:
        assert f.attrs["status"] == "failed"
    assert (out / rows[1]["folder"] / "checkpoint.h5").exists()  # its last good state, as a single run keeps it
    assert "member 1" in capsys.readouterr().out


def test_a_killed_sweep_resumes_and_loses_nothing(tmp_path, solo):
    """SIGKILL while member 1 runs (after its first checkpoint), then --restart: every member equals its solo run."""
    out = tmp_path / "sweep"
    proc = subprocess.Popen([sys.executable, "-m", "mps_warp", "sweep", write(tmp_path, SWEEP), "--out", str(out),
                             "--no-progress"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    checkpoint = out / "members" / "001_physics.viscosity=0.0001" / "checkpoint.h5"
    deadline = time.time() + 120
    while not checkpoint.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.02)
    assert checkpoint.exists(), proc.stderr.read().decode()[-2000:]
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    rows = read_table(out)
    assert [r["status"] for r in rows] == ["complete"]  # member 0 ended before the kill
    assert main(["sweep", "--restart", str(out), "--no-progress"]) == 0
    rows = read_table(out)
    assert [r["status"] for r in rows] == ["complete"] * 3
    for row, alone in zip(rows, solo):
        assert_same_results(out / row["folder"], alone)
    with h5py.File(out / rows[1]["folder"] / "results.h5") as f:
        assert f.attrs["restarted_at_step"] > 0  # member 1 went on from its checkpoint


def test_some_members_now_the_rest_on_restart(tmp_path, solo, capsys):
    """--members runs a subset (the manifest holds every member); --restart runs the rest; each its solo run."""
    out = tmp_path / "sweep"
    path = write(tmp_path, SWEEP)
    assert main(["sweep", path, "--out", str(out), "--no-progress", "--members", "0,2", "--parallel", "2"]) == 0
    assert [int(r["index"]) for r in read_table(out)] == [0, 2]
    assert "members 1 not run yet" in capsys.readouterr().out
    assert main(["sweep", "--restart", str(out), "--no-progress", "--members", "3"]) == 2  # no such member
    assert "within the sweep's members 0-2" in capsys.readouterr().err
    assert main(["sweep", "--restart", str(out), "--no-progress"]) == 0
    rows = read_table(out)
    assert [r["status"] for r in rows] == ["complete"] * 3
    for row, alone in zip(rows, solo):
        assert_same_results(out / row["folder"], alone)


@pytest.mark.parametrize("edit,needle", [
    (('"physics.viscosity"', '"physics.viscosty"'), "unknown key 'viscosty'"),
    (("[1.0e-6, 1.0e-4, 1.0e-3]", "[1.0e-6, -1.0]"), "member 1"),
    (("[1.0e-6, 1.0e-4, 1.0e-3]", "[]"), "empty list"),
    (("[run]", "[runs]"), "unknown section [runs]"),
    (("checkpoint_every = 10", "checkpoint_every = 'often'"), "checkpoint_every must be a int"),
    (('"physics.viscosity" = [1.0e-6, 1.0e-4, 1.0e-3]', '"physics.viscosity" = {from = 1.0, to = 2.0}'),
     "either count or step"),
])
def test_bad_input_exits_2_before_anything_is_written(tmp_path, capsys, edit, needle):
    out = tmp_path / "sweep"
    assert main(["sweep", write(tmp_path, SWEEP.replace(*edit)), "--out", str(out), "--no-progress"]) == 2
    assert needle in capsys.readouterr().err
    assert not out.exists()


def test_ranges_products_and_zips():
    from mps_warp.sweep import parse_sweep

    text = SWEEP.replace('"physics.viscosity" = [1.0e-6, 1.0e-4, 1.0e-3]',
                         '"wavemaker.period" = {from = 0.6, to = 1.4, count = 9}\n"time.dt" = [0.0005, 0.001]')
    product = parse_sweep(text, f"{CASES}/x.toml")
    assert len(product.members) == 18
    assert product.vary["wavemaker.period"] == pytest.approx([0.6 + 0.1 * k for k in range(9)])
    zipped = parse_sweep(text.replace('name = "mini"', 'name = "mini"\nmode = "zip"').replace(
        "count = 9", "step = 0.8"), f"{CASES}/x.toml")
    assert [m.values for m in zipped.members] == [{"wavemaker.period": 0.6, "time.dt": 0.0005},
                                                  {"wavemaker.period": 1.4, "time.dt": 0.001}]


def test_the_python_api(tmp_path):
    import mps_warp as mw

    case = mw.load_case(f"{CASES}/dam_break.toml", ["time.end=0.01", "output.vtk=false"])
    changed = mw.override(case, {"physics.viscosity": 1e-4})
    assert changed.physics.viscosity == 1e-4 and case.physics.viscosity != 1e-4
    result = mw.run(changed, out=tmp_path / "run", log=lambda *a: None)
    assert result.results.complete and result.summary.steps == len(result.results.steps["time"])
    figures = mw.headline(result.results)
    assert figures["steps"] == result.summary.steps
    sim = mw.Simulation(changed)
    sim.advance(0.01)
    np.testing.assert_array_equal(sim.fields()["x"], _final_x(tmp_path / "run"))
    sampled = mw.Simulation(changed)
    times = list(sampled.samples(every=3))
    steps = result.summary.steps
    assert len(times) == -(-steps // 3) and times[-1] == sampled.time and sampled.step_count == steps
    np.testing.assert_array_equal(sampled.fields()["x"], _final_x(tmp_path / "run"))
    with pytest.raises(mw.CaseError, match="unknown key"):
        mw.override(case, {"physics.viscosty": 1.0})


def _final_x(folder):
    with h5py.File(folder / "results.h5") as f:
        x, ids = f["final/x"][:], f["final/id"][:]
    out = np.empty_like(x)
    out[ids] = x
    return out


def test_the_dask_path_on_a_local_cluster_of_cpu_workers(tmp_path, solo):
    pytest.importorskip("distributed")
    text = SWEEP.replace("[1.0e-6, 1.0e-4, 1.0e-3]", "[1.0e-6, 1.0e-4]")
    out = tmp_path / "sweep"
    assert main(["sweep", write(tmp_path, text), "--out", str(out), "--no-progress", "--dask", "--workers", "2"]) == 0
    rows = read_table(out)
    assert [r["status"] for r in rows] == ["complete"] * 2
    for row, alone in zip(rows, solo):
        assert_same_results(out / row["folder"], alone)


def test_a_dask_worker_that_dies_loses_only_its_member_in_flight(tmp_path, solo):
    """The worker running member 0 is killed once that member has a checkpoint: Dask runs the member again on a new
    worker, it continues from its checkpoint, and both members equal their solo runs."""
    distributed = pytest.importorskip("distributed")
    from mps_warp.sweep import load_sweep, run_sweep

    text = SWEEP.replace("[1.0e-6, 1.0e-4, 1.0e-3]", "[1.0e-6, 1.0e-4]").replace("0.03", "0.06")
    out = tmp_path / "sweep"
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True)
    checkpoint = out / "members" / "000_physics.viscosity=1e-06" / "checkpoint.h5"
    killed = []

    def killer():
        client = distributed.Client(cluster)
        deadline = time.time() + 180
        while not checkpoint.exists() and time.time() < deadline:
            time.sleep(0.02)
        pids = list(client.run(os.getpid).values())
        os.kill(pids[0], signal.SIGKILL)
        killed.append(pids[0])
        client.close()

    import threading

    thread = threading.Thread(target=killer)
    thread.start()
    try:
        rows = run_sweep(load_sweep(write(tmp_path, text)), out, "cpu", dask=True, scheduler=cluster.scheduler_address,
                         progress=False, log=lambda *a: None)
    finally:
        thread.join()
        cluster.close()
    assert killed, "the worker was not killed"
    assert [r["status"] for r in rows] == ["complete"] * 2
    with h5py.File(out / rows[0]["folder"] / "results.h5") as f:
        assert f.attrs["restarted_at_step"] > 0  # member 0 continued from its checkpoint
    solo_long = tmp_path / "solo0"
    assert main(["run", f"{CASES}/dam_break.toml", "--out", str(solo_long), "--no-progress", "--set", "time.end=0.06",
                 "--set", "output.vtk=false", "--set", "physics.viscosity=1.0e-6"]) == 0
    assert_same_results(out / rows[0]["folder"], solo_long)


@pytest.mark.parametrize("name", sorted(p.name for p in (Path(CASES) / "sweeps").glob("*.toml")))
def test_shipped_sweep_files_validate(name):
    """Every sweep file in cases/sweeps/ loads and every member passes the solver's checks (mps_warp/sweep.py
    validate_members), the members the paper-resolution ones included."""
    from mps_warp.sweep import load_sweep, validate_members

    sweep = load_sweep(Path(CASES) / "sweeps" / name)
    validate_members(sweep, log=lambda *a: None)
    assert len(sweep.members) >= 3


@pytest.mark.parametrize("name", ["roll_rao.toml", "roll_rao_coarse.toml"])
def test_every_rao_member_has_a_steady_window(name):
    """The RAO sweeps' tank and run length leave every member at least MIN_STEADY_PERIODS whole wave periods at the
    box between the ramped wave's arrival and the beach's reflection (in the shipped 5.5 m tank run for 8 s the 1.0,
    1.2 and 1.4 s members had 1, 0 and 0: docs/roll_rao.md)."""
    from mps_warp.analysis.body_report import body_window
    from mps_warp.analysis.sweep_report import MIN_STEADY_PERIODS
    from mps_warp.physics.wavemaker import regular_wave
    from mps_warp.sweep import load_sweep

    sweep = load_sweep(Path(CASES) / "sweeps" / name)
    for m in sweep.members:
        case = sweep.member_case(m)
        t_open, t_close = body_window(case, case.body[0].center[0], case.time.end)
        assert (t_close - t_open) // regular_wave(case).period >= MIN_STEADY_PERIODS, m.values
