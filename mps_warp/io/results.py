"""Reading a run's results.h5 (layout: docs/output.md) into numpy arrays: the case, the run's status, the step
diagnostics, the gauges and the bodies' histories. What the reports, `mps-warp compare`, the sweep's table and a
user's notebook read."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from ..case import validate
from ..errors import CaseError

RESULTS = "results.h5"


def open_h5(path: Path, missing: str, what: str) -> h5py.File:
    """An HDF5 file opened for reading, or a CaseError: `missing` if it is not there, else `what` cannot be read."""
    if not path.exists():
        raise CaseError(missing)
    try:
        return h5py.File(path, "r")
    except OSError as e:
        raise CaseError(f"{what} cannot be read: {e}") from None


@dataclass
class Results:
    folder: Path
    case: object  # the case as resolved (mps_warp.case.Case)
    status: str  # "running", "complete" or "failed"
    message: str  # the diagnosis of a failed run
    attrs: dict  # every attribute of results.h5 (device, versions, particle counts, wall time, ...)
    steps: dict[str, np.ndarray]  # steps/<field>, one value per step
    gauge_time: np.ndarray | None = None
    gauges: dict[str, tuple[float, np.ndarray]] = field(default_factory=dict)  # name -> (x [m], elevation [m])
    bodies: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)  # name -> time, x, ..., torque_pressure
    body_attrs: dict[str, dict] = field(default_factory=dict)  # name -> mass, inertia, cog, polygon, dofs, ...

    @property
    def complete(self) -> bool:
        return self.status == "complete"


def _gauge_x(dataset, name: str, placed: dict[str, float], path: Path) -> float:
    """A gauge's position: its dataset's attribute x, or (files written before the attribute existed) the case's
    gauge of that name; a CaseError if neither says."""
    if "x" in dataset.attrs:
        return float(dataset.attrs["x"])
    if name in placed:
        return float(placed[name])
    raise CaseError(f"{str(path)!r}: gauges/{name} has no position (no attribute x, and the run's case has no gauge "
                    f"of that name)")


def read_results(folder: str | Path) -> Results:
    """A run folder's results (CaseError if it holds no readable results.h5)."""
    folder = Path(folder)
    path = folder / RESULTS
    with open_h5(path, f"{str(folder)!r} holds no {RESULTS}", f"{str(path)!r}") as f:
        case = validate(json.loads(f["case/resolved"][()]))
        attrs = {k: (v.item() if hasattr(v, "item") else v) for k, v in f.attrs.items()}
        steps = {name: f["steps"][name][:] for name in f["steps"]} if "steps" in f else {}
        out = Results(folder, case, str(attrs.get("status", "?")), str(attrs.get("message", "")), attrs, steps)
        if "gauges" in f:
            out.gauge_time = f["gauges/time"][:]
            placed = {(g.name or f"g{k}"): g.x for k, g in enumerate(case.gauge)}
            out.gauges = {name: (_gauge_x(f["gauges"][name], name, placed, path), f["gauges"][name][:].astype(float))
                          for name in f["gauges"] if name != "time"}
        if "bodies" in f:
            for name, g in f["bodies"].items():
                out.bodies[name] = {key: g[key][:] for key in g if isinstance(g[key], h5py.Dataset)}
                out.body_attrs[name] = {k: (v.item() if hasattr(v, "item") and np.ndim(v) == 0 else v)
                                        for k, v in g.attrs.items()}
    return out
