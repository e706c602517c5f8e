"""The run loop: step the solver to the end time, write frames and diagnostics, checkpoints, print a summary."""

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
from ..physics.solver import Solver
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
    if name not in ("cpu", "cuda") and not (name.startswith("cuda:") and name[5:].isdigit()):
        raise CaseError(f"--device {name!r}: expected cpu, cuda or cuda:N")
    available = [str(d) for d in wp.get_devices()]
    if name == "cuda":
        name = "cuda:0"
    if name not in available:
        raise CaseError(f"--device {name!r} is not available here; available: {', '.join(available)}")
    return wp.get_device(name)


def restart_run(folder: str | Path, device=None, progress: bool = True, log=print, checkpoint_every: int = 0):
    """Continue the run in `folder` from its checkpoint (the case is the one the checkpoint holds)."""
    case, attrs, state = read_checkpoint(Path(folder))
    if device is None:
        device = attrs["device"]
    return run_case(case, device, folder, progress, log, checkpoint_every, resume=(attrs, state))


def run_case(case, device=None, out: str | Path | None = None, progress: bool = True, log=print,
             checkpoint_every: int = 0, resume=None) -> Summary:
    """Run a validated case. Bad input raises CaseError before anything is written; a failure during the run
    raises SimulationError after marking results.h5 failed (the frames and steps written so far stay valid).
    checkpoint_every > 0 writes DIR/checkpoint.h5 every so many steps; `resume` (from restart_run) continues
    from one."""
    if checkpoint_every < 0:
        raise CaseError(f"--checkpoint-every {checkpoint_every}: must be 0 (off) or a positive number of steps")
    device = resolve_device(device)
    if case.output.vtk and pyvista_or_none() is None:
        raise CaseError("output.vtk = true needs pyvista, which is not installed: pip install pyvista, or run "
                        "with --set output.vtk=false")
    solver = Solver(case, device)  # geometry and time-step checks: CaseError before any output
    folder = Path(out) if out is not None else Path("runs") / case.case.name
    usable_folder(folder, "--out" if out is not None else "the output folder")
    if resume is not None:
        attrs, state = resume
        if state["particles"]["x"].shape[0] != solver.state.count:
            raise CaseError(f"the checkpoint holds {state['particles']['x'].shape[0]} particles, the case makes "
                            f"{solver.state.count}")
        solver.load_state_dict(state)
        output = RunOutput(folder, solver, str(device), resume_from=folder / NAME)
        log(f"mps-warp: restarting from the checkpoint at step {solver.step_count}, t = {solver.time:.6g} s")
    else:
        output = RunOutput(folder, solver, str(device))
    log(f"mps-warp: {case.case.name}: {solver.particles.count:,} particles "
        f"({', '.join(f'{n:,} {k}' for k, n in solver.particles.counts().items())}) on {device}; "
        f"dt = {case.time.dt:g} s, end = {case.time.end:g} s; stages: {', '.join(solver.stage_names)}")
    for warning in solver.warnings:
        log(f"mps-warp: warning: {warning}")
    for b in solver.bodies:
        if np.any(b.geometry.shift != 0):
            dx, dy = 1000 * b.geometry.shift
            log(f"mps-warp: body {b.name}: its faces lie between lattice lines; moved by ({dx:+.2f}, {dy:+.2f}) mm onto "
                f"the lattice, with its centre of gravity")
    log(f"mps-warp: output in {folder}")
    if not kernels_cached(device):
        log("mps-warp: compiling kernels, first run only (about a minute on a CPU; cached for later runs)")
    bar = _progress_bar(case.time.end, progress)
    interval = case.output.frame_interval
    steps_before = solver.step_count
    started = time.perf_counter()
    try:
        if resume is None:
            output.write_frame()
            next_frame = interval
        else:
            next_frame = float(resume[0]["next_frame"])
            if bar is not None:
                bar.update(solver.time)
        while solver.time < case.time.end - 1e-9 * case.time.end:
            info = solver.step()
            output.record_step(info)
            if solver.time >= next_frame - 1e-9 * interval or solver.time >= case.time.end - 1e-9 * case.time.end:
                output.write_frame()
                while next_frame <= solver.time + 1e-9 * interval:
                    next_frame += interval
            if checkpoint_every and solver.step_count % checkpoint_every == 0:
                write_checkpoint(folder, solver, output, next_frame)
            if bar is not None:
                bar.update(info.dt)
                bar.set_postfix_str(f"step {info.step} cg {info.cg_iterations} |v| {info.max_velocity:.3g}",
                                    refresh=False)
        output.wait_for_frames()  # the last frame on disk before the run counts as done
    except SimulationError as e:
        if bar is not None:
            bar.close()
        solver.restore_last_good()
        path = write_checkpoint(folder, solver, output, next_frame)
        e.args = (f"{e}; the last good state (step {solver.step_count}, t = {solver.time:.6g} s) is in {path}",)
        output.close("failed", str(e))
        raise
    except BaseException as e:
        if bar is not None:
            bar.close()
        output.close("failed", f"{type(e).__name__}: {e}")
        raise
    if bar is not None:
        bar.close()
    wp.synchronize_device(device)
    summary = Summary(solver.particles.count, solver.step_count - steps_before, solver.time,
                      time.perf_counter() - started, str(device))
    output.write_final_state()
    output.close("complete", "", {"steps": solver.step_count, "wall_time": summary.wall_time,
                                   "particle_steps_per_second": summary.particle_steps_per_second})
    remove(folder)  # the run is complete: its checkpoint has served
    log("mps-warp: " + summary.text())
    return summary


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
