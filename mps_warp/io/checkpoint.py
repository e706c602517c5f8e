"""Checkpoints: the whole state of a run in DIR/checkpoint.h5, written atomically (a temporary file, then a
rename), so that `mps-warp run --restart DIR` continues a stopped or killed run exactly where it was.

A checkpoint holds the case (text, overrides, path), the solver's state as its owners give it
(`Solver.state_dict()`, runtime/state.py: `state/<owner>/<field>` datasets and each owner's host values as JSON in
the group's `host` attribute), the next frame time, and every step diagnostic, gauge reading and frame written so
far. On restart results.h5 is written anew from it, and frame files written after it are removed, so the restarted
run's output is the output of a run that went straight through. On the same device the continued run is identical
bit for bit.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np

from .. import __version__
from ..case import parse_case
from ..errors import CaseError
from .results import open_h5

NAME = "checkpoint.h5"
FORMAT = 2  # the layout of state/: one group per owner of the solver's state


def write_checkpoint(folder: Path, solver, output, next_frame: float) -> Path:
    output.flush()
    path = Path(folder) / NAME
    tmp = path.with_suffix(".h5.tmp")
    case = solver.case
    with h5py.File(tmp, "w") as f:
        f.attrs["mps_warp_version"] = __version__
        f.attrs["format"] = FORMAT
        f.attrs["device"] = str(solver.device)
        f.attrs["step"] = solver.step_count
        f.attrs["time"] = solver.time
        f.attrs["next_frame"] = next_frame
        f["case/text"] = case.text
        f["case/overrides"] = json.dumps(case.overrides)
        f["case"].attrs["path"] = case.path
        f["case"].attrs["name"] = case.case.name
        for owner, state in solver.state_dict().items():
            group = f.create_group(f"state/{owner}")
            host = {}
            for name, value in state.items():
                if isinstance(value, np.ndarray):
                    group[name] = value
                else:
                    host[name] = value
            group.attrs["host"] = json.dumps(host)
        output.copy_history(f.create_group("history"))
    os.replace(tmp, path)
    return path


def read_checkpoint(folder: Path):
    """(case, checkpoint attributes, the solver's state by owner) from DIR/checkpoint.h5."""
    path = Path(folder) / NAME
    with open_h5(path, f"--restart {str(folder)!r}: no {NAME} there (run with --checkpoint-every N to write one)",
                 f"--restart {str(folder)!r}: {NAME}") as f:
        if int(f.attrs.get("format", 1)) != FORMAT:
            raise CaseError(f"--restart {str(folder)!r}: {NAME} was written by an earlier version of mps-warp "
                            f"(checkpoint format {int(f.attrs.get('format', 1))}, this version reads {FORMAT}): run the "
                            "case again from the start")
        text = f["case/text"][()].decode()
        overrides = json.loads(f["case/overrides"][()])
        case = parse_case(text, overrides, name=f["case"].attrs["name"], path=f["case"].attrs["path"])
        attrs = {k: f.attrs[k] for k in f.attrs}
        state = {}
        for owner, group in f["state"].items():
            state[owner] = {name: group[name][()] for name in group}
            state[owner].update(json.loads(group.attrs["host"]))
    return case, attrs, state


def remove(folder: Path) -> None:
    for name in (NAME, NAME + ".tmp"):
        p = Path(folder) / name
        if p.exists():
            p.unlink()
