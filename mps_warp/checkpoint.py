"""Checkpoints: the whole state of a run in DIR/checkpoint.h5, written atomically (a temporary file, then a
rename), so that `mps-warp run --restart DIR` continues a stopped or killed run exactly where it was.

A checkpoint holds the case (text, overrides, path), the particle fields the step reads (positions,
velocities, pressure, number density, surface flags) and their memory order (`id`, kernels/reorder.py), where the
neighbour list was last built (it is kept from step to step, mps_warp/neighbours.py), the
solver's clock (step, time, last maximum speed), the next frame time, and every step diagnostic, gauge reading
and frame written so far. On restart results.h5 is written anew from it, and frame files written after it are
removed, so the restarted run's output is the output of a run that went straight through. On the same device the
continued run is identical bit for bit.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import warp as wp

from . import __version__
from .case import parse_case
from .errors import CaseError

STATE_FIELDS = ("x", "v", "p", "n", "surface")
NAME = "checkpoint.h5"


def write_checkpoint(folder: Path, solver, output, next_frame: float) -> Path:
    output.flush()
    path = Path(folder) / NAME
    tmp = path.with_suffix(".h5.tmp")
    case = solver.case
    with h5py.File(tmp, "w") as f:
        f.attrs["mps_warp_version"] = __version__
        f.attrs["device"] = str(solver.device)
        f.attrs["step"] = solver.step_count
        f.attrs["time"] = solver.time
        f.attrs["max_speed"] = solver.max_speed
        f.attrs["next_frame"] = next_frame
        f.attrs["bodies"] = json.dumps([b.state() for b in solver.bodies])
        f["case/text"] = case.text
        f["case/overrides"] = json.dumps(case.overrides)
        f["case"].attrs["path"] = case.path
        f["case"].attrs["name"] = case.case.name
        for name in STATE_FIELDS:
            f[f"state/{name}"] = getattr(solver.state, name).numpy()
        f["state/id"] = solver.state.id.numpy()  # the memory order (kernels/reorder.py)
        # where the neighbour list was last built (it is kept from step to step): rebuilt there on restart
        f["state/list_origin"], f.attrs["list_stale"] = solver.nlist.origin()
        # the multigrid's kept coarse operators (ppe.multigrid_every): a restart takes them up as they are
        for name, value in solver.pressure.kept_preconditioner().items():
            f[f"multigrid/{name}"] = value
        output.copy_history(f.create_group("history"))
    os.replace(tmp, path)
    return path


def read_checkpoint(folder: Path):
    """(case, checkpoint attributes, state arrays) from DIR/checkpoint.h5."""
    path = Path(folder) / NAME
    if not path.exists():
        raise CaseError(f"--restart {str(folder)!r}: no {NAME} there (run with --checkpoint-every N to write one)")
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise CaseError(f"--restart {str(folder)!r}: {NAME} cannot be read: {e}") from None
    with f:
        text = f["case/text"][()].decode()
        overrides = json.loads(f["case/overrides"][()])
        case = parse_case(text, overrides, name=f["case"].attrs["name"], path=f["case"].attrs["path"])
        attrs = {k: f.attrs[k] for k in f.attrs}
        state = {name: f[f"state/{name}"][:] for name in STATE_FIELDS + ("id", "list_origin")
                 if f"state/{name}" in f}
        if "multigrid" in f:
            state["multigrid"] = {name: f[f"multigrid/{name}"][:] for name in f["multigrid"]}
    return case, attrs, state


def load_state(solver, attrs: dict, state: dict) -> None:
    if state["x"].shape[0] != solver.state.count:
        raise CaseError(f"the checkpoint holds {state['x'].shape[0]} particles, the case makes {solver.state.count}")
    if "id" in state:  # a reordered run: put the new solver's particles in the checkpoint's memory order first
        solver.apply_permutation(wp.array(state["id"], dtype=wp.int32, device=solver.device))
    for name in STATE_FIELDS:
        getattr(solver.state, name).assign(wp.array(state[name], dtype=getattr(solver.state, name).dtype,
                                                    device="cpu"))
    if "list_origin" in state:  # else (a checkpoint from before 2026-12-16) the list is built at the first step
        solver.nlist.restore(state["list_origin"], int(attrs.get("list_stale", 1)))
    # else (a checkpoint from before ppe.multigrid_every) the coarse operators are built at the first step
    solver.pressure.restore_preconditioner(state.get("multigrid"))
    solver.step_count = int(attrs["step"])
    solver.time = float(attrs["time"])
    solver.max_speed = float(attrs["max_speed"])
    for b, saved in zip(solver.bodies, json.loads(attrs.get("bodies", "[]"))):
        b.load_state(saved)


def remove(folder: Path) -> None:
    for name in (NAME, NAME + ".tmp"):
        p = Path(folder) / name
        if p.exists():
            p.unlink()


