"""Several runs on one device at once: each on a CUDA stream of its own, stepped so that the GPU works on the other
runs' steps while the host prepares or checks one.

Every run's step is queued (`Run.begin_step`: its host work, its graph, its read-back); then the runs are visited in
turn, each one's step completed (`Run.end_step`: waits for that run's stream only, checks, writes) and its next step
queued at once. Each run is its own solver with its own arrays, graph and stream, so its answers are its solo run's
on the same device bit for bit (nothing is shared but the GPU's time). A run that fails is recorded and dropped; the
others go on. On the CPU the runs' steps interleave one after the other (Warp's CPU kernels run on one thread)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import warp as wp

from ..errors import CaseError, SimulationError
from .run import Run


@dataclass
class Outcome:
    """How one run of an ensemble ended."""

    status: str  # "complete", "failed" (a SimulationError: the diagnosis in message) or "error" (anything else)
    message: str = ""
    wall_time: float = 0.0  # from its start to its end [s]
    steps: int = 0
    particle_steps_per_second: float = 0.0
    extra: dict = field(default_factory=dict)


def new_stream(device):
    """A CUDA stream of its own on `device`, or None on the CPU."""
    device = wp.get_device(device)
    return wp.Stream(device) if device.is_cuda else None


def run_together(runs: list[Run], on_step=None, on_done=None) -> list[Outcome]:
    """Step `runs` (started or not) to their ends; on_step(run, info) after each step, on_done(run, outcome) when a
    run ends. A run's failure is its outcome; a KeyboardInterrupt stops every run (marked failed).

    Pipelined: every run's first step is queued, then the runs are visited in turn, and each run's next step is
    queued as soon as its last one has been completed, so the GPU works on the others' queued steps while the host
    completes one (no barrier between rounds). Each run still alternates begin_step / end_step on its own arrays and
    stream, so the order of the runs' steps among themselves does not change any run's numbers."""
    outcomes: dict[int, Outcome] = {}
    active = []
    for k, run in enumerate(runs):
        try:
            if run.status == "new":
                run.start()
            active.append(k)
        except (CaseError, SimulationError) as e:
            outcomes[k] = _ended(run, "failed", str(e), on_done)
    queued: set[int] = set()

    def begin(k: int) -> None:
        run = runs[k]
        try:
            run.begin_step()
            queued.add(k)
        except SimulationError as e:
            outcomes[k] = _ended(run, "failed", str(e), on_done)
        except Exception as e:  # noqa: BLE001 - one run's bug must not stop the others
            outcomes[k] = _ended(run, "error", f"{type(e).__name__}: {e}", on_done)

    try:
        for k in active:
            if not runs[k].done:
                begin(k)
        while active:
            for k in active:
                run = runs[k]
                if k in queued:
                    queued.discard(k)
                    try:
                        info = run.end_step()
                    except SimulationError as e:
                        outcomes[k] = _ended(run, "failed", str(e), on_done)
                        continue
                    except Exception as e:  # noqa: BLE001
                        outcomes[k] = _ended(run, "error", f"{type(e).__name__}: {e}", on_done)
                        continue
                    if on_step is not None:
                        on_step(run, info)
                if not run.done:
                    begin(k)
                    continue
                try:
                    summary = run.finish()
                    outcomes[k] = _ended(run, "complete", "", on_done, summary)
                except SimulationError as e:
                    outcomes[k] = _ended(run, "failed", str(e), on_done)
            active = [k for k in active if k not in outcomes]
    except KeyboardInterrupt:
        for k in active:
            runs[k].abort("KeyboardInterrupt: the sweep was interrupted")
        raise
    return [outcomes[k] for k in range(len(runs))]


def _ended(run: Run, status: str, message: str, on_done, summary=None) -> Outcome:
    if status != "complete":
        run.abort(message)  # a no-op where `fail` already marked it
    wall = summary.wall_time if summary else (time.perf_counter() - run.started if hasattr(run, "started") else 0.0)
    outcome = Outcome(status, message, wall, summary.steps if summary else run.solver.step_count,
                      summary.particle_steps_per_second if summary else 0.0)
    if on_done is not None:
        on_done(run, outcome)
    return outcome
