"""The Python API, for scripts and notebooks; the command line is a thin layer over it.

    import mps_warp as mw

    case = mw.load_case("cases/rolling_box.toml", ["time.end=2.0"])      # a validated case (CaseError if not)
    case = mw.override(case, {"wavemaker.period": 1.0})                   # a new case with keys changed
    result = mw.run(case, device="cuda", out="runs/box_T1")               # to its end: summary and results
    result.results.bodies["box"]["angle"]                                 # every history, as numpy arrays
    mw.headline(result.results)                                           # roll amplitude, M_B, H1, ...

    sim = mw.Simulation(case, device="cpu")                               # or step it yourself
    while sim.time < 0.5:
        info = sim.step()                                                 # one step's diagnostics
    for t in sim.samples(every=10):                                       # or to its end, reading every 10th
        ...
    sim.fields()["p"]                                                     # particle fields, in the initial order

    rows = mw.sweep("cases/sweeps/roll_rao_coarse.toml", out="runs/rao")  # a sweep: its table's rows
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .analysis.figures import headline
from .case import Case, load_case, parse_case
from .errors import CaseError
from .io.results import Results, read_results
from .io.run import Summary, resolve_device, run_case
from .physics.solver import Solver, StepInfo
from .sweep import load_sweep, restart_sweep, run_sweep
from .sweep import toml_value as _toml_value

__all__ = ["Case", "CaseError", "RunResult", "Results", "Simulation", "headline", "load_case", "override", "parse_case",
           "read_results", "run", "sweep"]


def override(case: Case, values: dict) -> Case:
    """A new validated case: `case` with {"section.key": value} (or "body[0].mass") changed, as `--set` would."""
    items = list(case.overrides) + [f"{key}={_toml_value(value)}" for key, value in values.items()]
    out = parse_case(case.text, items, name=case.case.name, path=case.path)
    return out


@dataclass
class RunResult:
    folder: Path
    summary: Summary

    @property
    def results(self) -> Results:
        """The run's results.h5 (read on each access)."""
        return read_results(self.folder)


def run(case: Case, device: str | None = None, out: str | Path | None = None, progress: bool = False,
        checkpoint_every: int = 0, log=print) -> RunResult:
    """Run a case to its end into `out` (default runs/<case name>), as `mps-warp run` does. CaseError for bad
    input (nothing written), SimulationError if it blows up (the output so far and the last good state kept)."""
    folder = Path(out) if out is not None else Path("runs") / case.case.name
    summary = run_case(case, device, folder, progress, log, checkpoint_every)
    return RunResult(folder, summary)


class Simulation:
    """A case on a device, stepped by hand (no output written): `step()`, `advance(t)`, the clock and the fields."""

    def __init__(self, case: Case, device: str | None = None):
        self.solver = Solver(case, resolve_device(device))

    @property
    def time(self) -> float:
        return self.solver.time

    @property
    def step_count(self) -> int:
        return self.solver.step_count

    def step(self) -> StepInfo:
        return self.solver.step()

    def advance(self, until: float) -> list[StepInfo]:
        """Steps until the simulated time reaches `until` (or the case's end time); their diagnostics."""
        end = min(until, self.solver.case.time.end)
        rows = []
        while self._before(end):
            rows.append(self.solver.step())
        return rows

    def _before(self, end: float) -> bool:
        """The clock is short of `end` by more than round-off."""
        return self.solver.time < end - 1e-9 * max(end, 1e-30)

    def samples(self, every: int = 1):
        """Steps to the case's end, yielding the time after every `every` steps and after the last: a loop body
        reads the state there (`fields()`, or `solver.state`'s arrays)."""
        if every < 1:
            raise ValueError(f"every must be >= 1, got {every}")
        end = self.solver.case.time.end
        while self._before(end):
            for _ in range(every):
                self.solver.step()
                if not self._before(end):
                    break
            yield self.solver.time

    def fields(self) -> dict[str, np.ndarray]:
        """Host copies of the particle fields (x, v, p, n, surface, kind, id) in the initial particle order."""
        state = self.solver.state.to_numpy()
        return {name: self.solver.initial_order(value) for name, value in state.items() if name != "parent"}


def sweep(path: str | Path, out: str | Path | None = None, device: str | None = None, parallel: int | None = None,
          dask: bool = False, scheduler: str | None = None, workers: int | None = None, restart: bool = False,
          overrides: list[str] | None = None, progress: bool = False, log=print,
          members: str | None = None) -> list[dict]:
    """Run a sweep file (mps_warp/sweep.py) into `out`, its base case changed by `overrides` (`--set`) for every
    member; or with restart=True continue the sweep in the folder `path`. `members` ('2,3', '0-3'): only those
    members now, the rest left for a restart. The table's rows (one dict per ended member: varied keys, status,
    wall time, headline figures)."""
    if restart:
        return restart_sweep(path, device, parallel, dask or None, scheduler, workers, progress=progress, log=log,
                             members=members)
    return run_sweep(load_sweep(path, overrides), out, device, parallel, dask or None, scheduler, workers,
                     progress=progress, log=log, members=members)

