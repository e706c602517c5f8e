"""The run loop: a case stepped to its end time into its output folder, with frames, diagnostics, checkpoints and a
summary. `Run` is one case's run, stepped whole (`step`) or in halves (`begin_step`, `end_step`) beside other runs
on one device (mps_warp/sweep.py); `run_case` and `restart_run` run one case through it with a progress bar."""

from __future__ import annotations

import glob
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import warp as wp

from .. import kernels
from ..errors import CaseError, SimulationError
from ..physics.solver import Solver, StepInfo
from .checkpoint import NAME, read_checkpoint, remove, write_checkpoint
from .output import RunOutput, pyvista_or_none


@dataclass
class Summary:
    particles: int
    steps: int
    simulated_time: float
    wall_time: float
    device: str

    @property
    def particle_steps_per_second(self) -> float:
        return self.particles * self.steps / max(self.wall_time, 1e-12)

    def text(self) -> str:
        return (f"{self.particles:,} particles, {self.steps:,} steps to t = {self.simulated_time:.4g} s on "
                f"{self.device} in {self.wall_time:.1f} s wall time: "
                f"{self.particle_steps_per_second:,.0f} particle-steps/s")


def resolve_device(name: str | None):
    """A Warp device from 'cpu', 'cuda' or 'cuda:N'; CaseError if it is not there."""
    name = name or "cpu"
    name = str(name)
    if name not in ("cpu", "cuda") and not (name.startswith("cuda:") and name[5:].isdigit()):
        raise CaseError(f"--device {name!r}: expected cpu, cuda or cuda:N")
    available = [str(d) for d in wp.get_devices()]
    if name == "cuda":
        name = "cuda:0"
    if name not in available:
        raise CaseError(f"--device {name!r} is not available here; available: {', '.join(available)}")
    return wp.get_device(name)


class Run:
    """One case's run into `folder`. Bad input raises CaseError from the constructor, before anything is written; a
    step that fails raises SimulationError from `end_step` after `fail` has kept the last good state and marked
    results.h5 failed (the frames and steps written so far stay valid)."""

    def __init__(self, case, device=None, folder: str | Path | None = None, checkpoint_every: int = 0,
                 resume=None, log=print, stream=None, what: str = "--out"):
        """checkpoint_every > 0 writes FOLDER/checkpoint.h5 every so many steps; `resume` = (attributes, state) of
        a checkpoint (read_checkpoint) continues from it; stream: a CUDA stream of the run's own."""
        if checkpoint_every < 0:
            raise CaseError(f"--checkpoint-every {checkpoint_every}: must be 0 (off) or a positive number of steps")
        self.case = case
        self.device = resolve_device(device)
        if case.output.vtk and pyvista_or_none() is None:
            raise CaseError("output.vtk = true needs pyvista, which is not installed: pip install pyvista, or run "
                            "with --set output.vtk=false")
        self.solver = Solver(case, self.device, stream=stream)  # geometry and time-step checks: CaseError first
        self.folder = Path(folder) if folder is not None else Path("runs") / case.case.name
        usable_folder(self.folder, what if folder is not None else "the output folder")
        self.checkpoint_every = checkpoint_every
        self.log = log
        self.resume = resume
        self.output: RunOutput | None = None
        self.summary: Summary | None = None
        self.status = "new"
        self.message = ""

    @property
    def done(self) -> bool:
        return self.solver.clock.done

    def start(self) -> None:
        """results.h5 written anew (with a resumed run's history) and the first frame; the run's banner logged."""
        solver, case, log = self.solver, self.case, self.log
        if self.resume is not None:
            attrs, state = self.resume
            if state["particles"]["x"].shape[0] != solver.state.count:
                raise CaseError(f"the checkpoint holds {state['particles']['x'].shape[0]} particles, the case makes "
                                f"{solver.state.count}")
            solver.load_state_dict(state)
            self.output = RunOutput(self.folder, solver, str(self.device), resume_from=self.folder / NAME)
            self.next_frame = float(attrs["next_frame"])
            log(f"mps-warp: restarting from the checkpoint at step {solver.step_count}, t = {solver.time:.6g} s")
        else:
            self.output = RunOutput(self.folder, solver, str(self.device))
        log(f"mps-warp: {case.case.name}: {solver.particles.count:,} particles "
            f"({', '.join(f'{n:,} {k}' for k, n in solver.particles.counts().items())}) on {self.device}; "
            f"dt = {case.time.dt:g} s, end = {case.time.end:g} s; stages: {', '.join(solver.stage_names)}")
        for warning in solver.warnings:
            log(f"mps-warp: warning: {warning}")
        for b in solver.bodies:
            if np.any(b.geometry.shift != 0):
                dx, dy = 1000 * b.geometry.shift
                log(f"mps-warp: body {b.name}: its faces lie between lattice lines; moved by ({dx:+.2f}, {dy:+.2f}) "
                    "mm onto the lattice, with its centre of gravity")
        log(f"mps-warp: output in {self.folder}")
        if self.resume is None:
            self._guard(self.output.write_frame)
            self.next_frame = case.output.frame_interval
        self.status = "running"
        self.steps_before = solver.step_count
        self.started = time.perf_counter()

    def step(self) -> StepInfo:
        self.begin_step()
        return self.end_step()

    def begin_step(self) -> None:
        self._guard(self.solver.begin_step)

    def end_step(self) -> StepInfo:
        """The step's diagnostics recorded, a frame and a checkpoint written when due."""
        return self._guard(self._end_step)

    def _end_step(self) -> StepInfo:
        solver, case, output = self.solver, self.case, self.output
        info = solver.end_step()
        output.record_step(info)
        interval, end = case.output.frame_interval, case.time.end
        if solver.time >= self.next_frame - 1e-9 * interval or solver.time >= end - 1e-9 * end:
            output.write_frame()
            while self.next_frame <= solver.time + 1e-9 * interval:
                self.next_frame += interval
        if self.checkpoint_every and solver.step_count % self.checkpoint_every == 0:
            self.write_checkpoint()
        return info

    def write_checkpoint(self) -> Path:
        return write_checkpoint(self.folder, self.solver, self.output, self.next_frame)

    def _guard(self, fn):
        """fn(), with a failure kept on disk: a SimulationError keeps the last good state (`fail`), anything else
        marks the run failed; both are raised again."""
        try:
            return fn()
        except SimulationError as e:
            self.fail(e)
            raise
        except BaseException as e:
            self.abort(f"{type(e).__name__}: {e}")
            raise

    def fail(self, error: SimulationError) -> None:
        """After a failed step: the last good state in the checkpoint, results.h5 marked failed with the diagnosis
        (the error's message gains where the last good state is)."""
        if self.status != "running" and self.status != "new":
            return
        solver = self.solver
        solver.restore_last_good()
        if self.output is not None:
            path = write_checkpoint(self.folder, solver, self.output, self.next_frame)
            error.args = (f"{error}; the last good state (step {solver.step_count}, t = {solver.time:.6g} s) is in "
                          f"{path}",)
        self.status, self.message = "failed", str(error)
        if self.output is not None:
            self.output.close("failed", str(error))

    def abort(self, message: str) -> None:
        if self.status in ("failed", "complete"):
            return
        self.status, self.message = "failed", message
        if self.output is not None:
            self.output.close("failed", message)

    def finish(self) -> Summary:
        """The run at its end: the last frame on disk, the final state, results.h5 marked complete, the checkpoint
        removed."""
        solver, output = self.solver, self.output
        self._guard(output.wait_for_frames)  # the last frame on disk before the run counts as done
        wp.synchronize_device(self.device)
        self.summary = Summary(solver.particles.count, solver.step_count - self.steps_before, solver.time,
                               time.perf_counter() - self.started, str(self.device))
        output.write_final_state()
        output.close("complete", "", {"steps": solver.step_count, "wall_time": self.summary.wall_time,
                                       "particle_steps_per_second": self.summary.particle_steps_per_second})
        remove(self.folder)  # the run is complete: its checkpoint has served
        self.status = "complete"
        self.log("mps-warp: " + self.summary.text())
        return self.summary


def restart_run(folder: str | Path, device=None, progress: bool = True, log=print, checkpoint_every: int = 0):
    """Continue the run in `folder` from its checkpoint (the case is the one the checkpoint holds)."""
    case, attrs, state = read_checkpoint(Path(folder))
    if device is None:
        device = attrs["device"]
    return run_case(case, device, folder, progress, log, checkpoint_every, resume=(attrs, state))


def run_case(case, device=None, out: str | Path | None = None, progress: bool = True, log=print,
             checkpoint_every: int = 0, resume=None) -> Summary:
    """Run a validated case to its end (see `Run`), with a progress bar."""
    run = Run(case, device, out, checkpoint_every, resume, log)
    if not kernels_cached(run.device):
        log("mps-warp: compiling kernels, first run only (about a minute on a CPU; cached for later runs)")
    run.start()
    bar = _progress_bar(case.time.end, progress)
    try:
        if bar is not None and run.solver.time > 0:
            bar.update(run.solver.time)
        while not run.done:
            info = run.step()
            if bar is not None:
                bar.update(info.dt)
                bar.set_postfix_str(f"step {info.step} cg {info.cg_iterations} |v| {info.max_velocity:.3g}",
                                    refresh=False)
    finally:
        if bar is not None:
            bar.close()
    return run.finish()


def usable_folder(folder: Path, what: str) -> None:
    """Make the output folder, or a CaseError naming it (a path through a file, no permission)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CaseError(f"{what} {str(folder)!r} cannot be created: {e.strerror or e}; give a folder you can write "
                        "to") from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise CaseError(f"{what} {str(folder)!r} is not writable; give a folder you can write to")


# The kernel modules every case launches (the others: bodies, gauges, shifting, ... only where a scene has them).
EVERY_CASE_MODULES = ("neighbours", "operators", "surface", "pressure", "integration", "linalg")


def kernels_cached(device) -> bool:
    """Whether Warp's kernel cache holds a build, for this kind of device, of each kernel module every case uses (a
    guess from the cache's folder names: a first run on a machine compiles them, for about a minute on a CPU)."""
    cache = wp.config.kernel_cache_dir
    if not cache or not os.path.isdir(cache):
        return False
    binary = "*.o" if not wp.get_device(device).is_cuda else "*.cu*"
    return all(glob.glob(os.path.join(cache, f"wp_{kernels.__name__}.{name}_*", binary))
               for name in EVERY_CASE_MODULES)


def _progress_bar(total: float, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="s", unit_scale=False, bar_format="{l_bar}{bar}| t {n:.4f}/{total:.4g} s "
                "[{elapsed}<{remaining}]{postfix}", dynamic_ncols=True)
