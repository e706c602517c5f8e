"""Run output: VTK frames (pyvista) with a .pvd series, and results.h5 (h5py). Layout: docs/output.md.

results.h5 is created with attribute status = "running" and only marked "complete" when the run ends
normally ("failed" with a message otherwise), so a partial file never looks complete. Step diagnostics
are appended in chunks and flushed at every frame: a crash loses at most the steps since the last frame.
"""

from __future__ import annotations

import datetime
import json
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import h5py
import numpy as np
import warp as wp

from .. import __version__
from ..errors import SimulationError
from ..physics.gauges import GAUGE_HALF_WIDTH, GAUGE_MIN_DENSITY
from ..physics.solver import Solver, StepInfo

STEP_FIELDS = {
    "time": ("f8", "s", "simulated time at the end of the step"),
    "dt": ("f8", "s", "time step"),
    "cg_iterations": ("i4", "", "conjugate-gradient iterations of the pressure solve"),
    "cg_residual": ("f8", "", "true relative residual |b - A p| / |b| of the pressure solve"),
    "max_velocity": ("f4", "m/s", "largest fluid particle speed"),
    "surface_count": ("i4", "", "fluid particles flagged as free surface"),
    "wall_time": ("f8", "s", "wall-clock seconds since the run started"),
}

OUR_FILES = ("results.h5", "frames.pvd", "frames")
# VTK frames: LZ4-compressed binary XML, written on a worker thread while the run goes on (VTK releases Python's
# lock while it writes); LZ4 writes a paper-scale frame several times faster than zlib for under three times the
# bytes (bench/NOTES.md). The main thread keeps only the device copy and the results.h5 part.
VTK_COMPRESSION = "lz4"
BODY_FIELDS = {  # bodies/<name>/<field>, one value per step; StepInfo.bodies rows in this order
    "x": ("m", "centre of gravity, x"),
    "y": ("m", "centre of gravity, y"),
    "angle": ("rad", "roll angle, anticlockwise positive"),
    "vx": ("m/s", "velocity of the centre of gravity, x"),
    "vy": ("m/s", "velocity of the centre of gravity, y"),
    "angular_velocity": ("rad/s", "roll rate"),
    "force_x": ("N/m", "fluid force (pressure and viscous), x"),
    "force_y": ("N/m", "fluid force (pressure and viscous), y"),
    "torque": ("N m/m", "fluid torque about the centre of gravity (pressure and viscous)"),
    "torque_pressure": ("N m/m", "pressure part of the torque: the buoyancy restoring moment M_B"),
}
HISTORY = ("steps", "gauges", "frames", "bodies")


def pyvista_or_none():
    try:
        import pyvista
    except ImportError:
        return None
    return pyvista


def _append(dataset, start: int, values) -> None:
    dataset.resize((start + len(values),))
    dataset[start:] = np.asarray(values)


class RunOutput:
    """Owns an output folder for one run."""

    def __init__(self, folder: str | Path, solver: Solver, device_name: str, resume_from: Path | None = None):
        """A new run's output, or with `resume_from` (a checkpoint file) the output of a run continued from it:
        results.h5 is written anew with the checkpoint's history, and frames written after it are removed."""
        self.folder = Path(folder)
        self.solver = solver
        case = solver.case
        self.vtk = case.output.vtk
        self.pv = pyvista_or_none() if self.vtk else None
        self.folder.mkdir(parents=True, exist_ok=True)
        self.frames: list[tuple[float, str]] = []
        self._writer = ThreadPoolExecutor(max_workers=1, thread_name_prefix="mps-warp-vtk") if self.vtk else None
        self._frame_in_flight: tuple[Future, str] | None = None
        self.pending: list[StepInfo] = []
        history = None
        if resume_from is not None:
            history = h5py.File(resume_from, "r")
            self.frames = [(float(t), name) for t, name in json.loads(history["history"].attrs["frames"])]
        keep = {name for _, name in self.frames}
        for name in OUR_FILES:  # a previous run's output in the same folder goes first (all but resumed frames)
            path = self.folder / name
            if path.is_dir():
                for item in path.iterdir():
                    if f"frames/{item.name}" not in keep:
                        item.unlink()
            elif path.exists():
                path.unlink()
        if self.vtk:
            (self.folder / "frames").mkdir(exist_ok=True)
        self.h5 = h5py.File(self.folder / "results.h5", "w")
        self._write_header(device_name, history)
        if history is not None:
            history.close()
            if self.vtk:
                self._write_pvd(self.frames)

    def _write_header(self, device_name: str, history=None) -> None:
        s, case, f = self.solver, self.solver.case, self.h5
        f.attrs["status"] = "running"
        f.attrs["message"] = ""
        f.attrs["mps_warp_version"] = __version__
        f.attrs["warp_version"] = wp.config.version
        f.attrs["device"] = device_name
        f.attrs["case_name"] = case.case.name
        f.attrs["created"] = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
        f.attrs["particle_count"] = s.particles.count
        for name, n in s.particles.counts().items():
            f.attrs[f"{name}_count"] = n
        f.attrs["stages"] = json.dumps(s.stage_names)
        f["case/text"] = case.text
        f["case/resolved"] = case.to_json()
        f["case/overrides"] = json.dumps(case.overrides)
        f["case"].attrs["path"] = case.path
        lat = f.create_group("lattice")
        for key, value in vars(s.lattice).items():
            lat.attrs[key] = value
        p = f.create_group("particles")
        p["kind"] = s.particles.kind
        p["initial_position"] = s.particles.x.astype(np.float32)
        if history is not None:  # resumed: the history so far, datasets still growable
            for name in HISTORY:
                if name in history["history"]:
                    history.copy(history["history"][name], f, name=name)
            f.attrs["restarted_at_step"] = int(history.attrs["step"])
        else:
            steps = f.create_group("steps")
            for name, (dtype, unit, doc) in STEP_FIELDS.items():
                d = steps.create_dataset(name, shape=(0,), maxshape=(None,), dtype=dtype, chunks=(4096,))
                d.attrs["unit"] = unit
                d.attrs["doc"] = doc
            if s.gauges.names:
                gauges = f.create_group("gauges")
                gauges.attrs["doc"] = ("surface elevation above the still-water level at each gauge, every step: the "
                                       f"highest fluid particle within {GAUGE_HALF_WIDTH:g} spacing of x with n >= "
                                       f"{GAUGE_MIN_DENSITY:g} n0, plus half a spacing; NaN where no water is found")
                gauges.attrs["still_water_level"] = s.gauges.still_level
                gauges.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8", chunks=(4096,))
                for name, g in zip(s.gauges.names, case.gauge):
                    d = gauges.create_dataset(name, shape=(0,), maxshape=(None,), dtype="f4", chunks=(4096,))
                    d.attrs["x"] = g.x
                    d.attrs["unit"] = "m"
            if s.walls.active:
                d = steps.create_dataset("paddle", shape=(0,), maxshape=(None,), dtype="f8", chunks=(4096,))
                d.attrs["unit"] = "m"
                d.attrs["doc"] = "wavemaker paddle displacement from its rest position at the end of the step"
            for b in s.bodies:
                g = f.create_group(f"bodies/{b.name}")
                g.attrs["mass"] = b.mass
                g.attrs["inertia"] = b.inertia
                g.attrs["cog"] = b.geometry.cog
                g.attrs["initial_angle"] = b.geometry.angle
                g.attrs["polygon"] = b.geometry.polygon
                g.attrs["dofs"] = json.dumps(dict(zip(("surge", "heave", "roll"), b.modes)))
                g.attrs["particles"] = np.asarray(s.particles.body_index[s.bodies.index(b)][[0, -1]])
                g.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8", chunks=(4096,))
                for name, (unit, doc) in BODY_FIELDS.items():
                    d = g.create_dataset(name, shape=(0,), maxshape=(None,), dtype="f8", chunks=(4096,))
                    d.attrs["unit"] = unit
                    d.attrs["doc"] = doc
                g.create_group("frames")
            frames = f.create_group("frames")
            frames.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8", chunks=(1024,))
            frames.create_dataset("step", shape=(0,), maxshape=(None,), dtype="i8", chunks=(1024,))
        f.flush()

    def record_step(self, info: StepInfo) -> None:
        self.pending.append(info)

    def flush(self) -> None:
        """Everything so far on disk (a checkpoint lists only frames that exist)."""
        self.wait_for_frames()
        self._flush_steps()
        self.h5.flush()

    def copy_history(self, group) -> None:
        """Steps, gauges and frames so far into `group` of a checkpoint file."""
        for name in HISTORY:
            if name in self.h5:
                self.h5.copy(self.h5[name], group, name=name)
        group.attrs["frames"] = json.dumps(self.frames)

    def _flush_steps(self) -> None:
        if not self.pending:
            return
        steps = self.h5["steps"]
        n0 = steps["time"].shape[0]
        n1 = n0 + len(self.pending)
        for name in STEP_FIELDS:
            _append(steps[name], n0, [getattr(info, name) for info in self.pending])
        if "paddle" in steps:
            _append(steps["paddle"], n0, [info.paddle for info in self.pending])
        if "gauges" in self.h5:
            gauges = self.h5["gauges"]
            _append(gauges["time"], n0, [info.time for info in self.pending])
            for k, name in enumerate(self.solver.gauges.names):
                _append(gauges[name], n0, [info.gauges[k] for info in self.pending])
        for k, b in enumerate(self.solver.bodies):
            g = self.h5[f"bodies/{b.name}"]
            _append(g["time"], n0, [info.time for info in self.pending])
            for column, name in enumerate(BODY_FIELDS):
                _append(g[name], n0, [info.bodies[k][column] for info in self.pending])
        self.pending.clear()

    def write_frame(self) -> None:
        s = self.solver
        self.wait_for_frames()  # one frame in flight at most: bounded memory, and its error surfaces here
        fields = s.state.to_numpy()  # copies, which the writer thread may hold while the run goes on
        index = len(self.frames)
        name = f"frames/frame_{index:05d}.vtp"
        self.frames.append((s.time, name))
        if self.vtk:
            future = self._writer.submit(self._write_frame_files, self.folder / name, fields, list(self.frames))
            self._frame_in_flight = (future, name)
        fr = self.h5["frames"]
        for key, value in (("time", s.time), ("step", s.step_count)):
            fr[key].resize((index + 1,))
            fr[key][index] = value
        self._write_body_snapshots(index, fields)
        self._flush_steps()
        self.h5.flush()

    def _write_body_snapshots(self, index: int, fields: dict) -> None:
        """bodies/<name>/frames/NNNNN: the particles within `window` body sizes of each body's centre."""
        for b in self.solver.bodies:
            window = b.geometry.spec.window
            if window <= 0:
                continue
            size = float(np.ptp(b.geometry.polygon, axis=0).max())
            near = np.abs(fields["x"][:, :2] - b.q[:2]).max(axis=1) <= window * size
            g = self.h5[f"bodies/{b.name}/frames"].create_group(f"{index:05d}")
            g.attrs["time"] = self.solver.time
            g.attrs["angle"] = b.q[2]
            g.attrs["cog"] = b.q[:2]
            g["x"] = fields["x"][near, :2].astype(np.float32)
            g["kind"] = fields["kind"][near].astype(np.int8)
            g["pressure"] = fields["p"][near].astype(np.float32)
            g["surface"] = fields["surface"][near].astype(np.int8)

    def _write_frame_files(self, path: Path, fields: dict, frames: list) -> None:
        """On the writer thread: the frame, then the series that lists it (never a file not yet written)."""
        self._write_vtp(path, fields)
        self._write_pvd(frames)

    def wait_for_frames(self) -> None:
        """Block until the frame being written is on disk; a failure to write it stops the run (SimulationError)."""
        pending, self._frame_in_flight = self._frame_in_flight, None
        if pending is None:
            return
        future, name = pending
        try:
            future.result()
        except Exception as error:  # noqa: BLE001 - whatever VTK or the disk raised, named in the message
            self._forget_last_frame()
            raise SimulationError(f"writing the VTK frame {name} failed: {type(error).__name__}: {error}; the "
                                  "frames before it are in the series (frames.pvd)",
                                  step=self.solver.step_count, time=self.solver.time) from error

    def _forget_last_frame(self) -> None:
        """Take the frame that could not be written out of the list and of results.h5 (frames/, the bodies'
        snapshots), so that nothing - a checkpoint, a restart's series - refers to it."""
        self.frames.pop()
        index = len(self.frames)
        if self.h5 is None:
            return
        for key in ("time", "step"):
            self.h5["frames"][key].resize((index,))
        for b in self.solver.bodies:
            snapshots = self.h5[f"bodies/{b.name}/frames"]
            if f"{index:05d}" in snapshots:
                del snapshots[f"{index:05d}"]

    def _write_vtp(self, path: Path, fields: dict) -> None:
        mesh = self.pv.PolyData(fields["x"].astype(np.float32))
        mesh.point_data["pressure"] = fields["p"]
        mesh.point_data["velocity"] = fields["v"]
        mesh.point_data["number_density"] = fields["n"] / self.solver.lattice.n0
        mesh.point_data["surface"] = fields["surface"].astype(np.int8)
        mesh.point_data["kind"] = fields["kind"].astype(np.int8)
        mesh.point_data["id"] = fields["id"]  # the initial index (particles/ in results.h5): the order changes
        mesh.save(path, binary=True, compression=VTK_COMPRESSION)

    def _write_pvd(self, frames: list) -> None:
        rows = "\n".join(f'    <DataSet timestep="{t:.9g}" part="0" file="{name}"/>' for t, name in frames)
        text = ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
                f"{rows}\n  </Collection>\n</VTKFile>\n")
        tmp = self.folder / "frames.pvd.tmp"
        tmp.write_text(text)
        tmp.replace(self.folder / "frames.pvd")

    def write_final_state(self) -> None:
        """The particle fields at the end time (group final/), for restarts and post-processing."""
        fields = self.solver.state.to_numpy()
        g = self.h5.create_group("final")
        g.attrs["time"] = self.solver.time
        g.attrs["step"] = self.solver.step_count
        for name in ("x", "v", "p", "n", "surface", "id"):
            g[name] = fields[name]

    def close(self, status: str, message: str = "", summary: dict | None = None) -> None:
        if self.h5 is None:
            return
        if self._writer is not None:
            try:
                self.wait_for_frames()
            except Exception as error:  # noqa: BLE001 - recorded, and a complete run becomes a failed one
                status, message = "failed", f"{message}; writing a VTK frame failed: {error}".lstrip("; ")
            self._writer.shutdown()
        self._flush_steps()
        self.h5.attrs["status"] = status
        self.h5.attrs["message"] = message
        for key, value in (summary or {}).items():
            self.h5.attrs[key] = value
        self.h5.close()
        self.h5 = None
