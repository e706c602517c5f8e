"""Sweeps: many runs of one base case with some keys varied, in one command.

    mps-warp sweep SWEEP.toml [--device cpu|cuda|cuda:N] [--out DIR] [--parallel N] [--dask] [--scheduler ADDR]
    mps-warp sweep --restart DIR

A sweep file (docs/sweeps.md) names a base case, the overrides every member shares (`[set]`) and the keys to vary
(`[vary]`: a list of values, or a range {from, to, count} / {from, to, step}); several varied keys combine as their
product, or pairwise with `mode = "zip"`. Every member is validated before the first one starts (bad input: exit 2,
nothing written). Each member runs into DIR/members/NNN_key=value/, exactly as `mps-warp run` of its case would
(the same files; `mps-warp report` works on it), with checkpoints every `checkpoint_every` steps; DIR/sweep.csv
lists each member's varied keys, status, wall time and headline figures (analysis/figures.py), rewritten as members
end. A member that blows up is recorded with its diagnosis and the others go on. `--restart DIR` continues an
interrupted sweep: members that ended are kept, the others continue from their checkpoints.

Where the members run: in this process, `parallel` of them at once on the device (io/ensemble.py: each on its own
CUDA stream), or with `--dask` on a Dask cluster (a LocalCluster on this machine with one worker per GPU, or CPU
workers; `--scheduler ADDRESS` submits to a running cluster), one task per member: a worker that dies loses only its
member in flight, which Dask runs again and which continues from its last checkpoint."""

from __future__ import annotations

import itertools
import json
import math
import os
import re
import time
from dataclasses import dataclass, field
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from .case import load_case
from .case.loading import read_input
from .errors import CaseError
from .io.sweep_table import MANIFEST, MEMBERS, TABLE, is_sweep, read_table, write_atomic, write_manifest, write_table

SECTIONS = {
    "sweep": {"name": str, "base": str, "description": str, "mode": str},
    "run": {"parallel": int, "checkpoint_every": int, "device": str, "dask": bool, "scheduler": str,
            "workers": int},
    "report": {"natural_period": float, "natural_period_source": str, "decrement": float, "theory": str,
               "theory_source": str, "gauges_from": float, "gauges_to": float},
}
MODES = ("product", "zip")
DEFAULT_CHECKPOINT_EVERY = 500


@dataclass
class Member:
    index: int
    values: dict  # varied key -> value
    folder: str  # under DIR/members/
    overrides: list[str]  # the base case's overrides: the sweep's [set], then the varied values
    end_time: float = 0.0


@dataclass
class Sweep:
    """A loaded, validated sweep file."""

    name: str
    path: str
    text: str
    base: str  # the base case's path
    mode: str
    set: dict  # key -> value, for every member
    vary: dict  # key -> [values]
    run: dict = field(default_factory=dict)
    report: dict = field(default_factory=dict)
    description: str = ""
    members: list[Member] = field(default_factory=list)

    def member_case(self, member: Member):
        return load_case(self.base, member.overrides)


# -- the sweep file ----------------------------------------------------------------------------------------------
def load_sweep(path: str | Path, base_overrides: list[str] | None = None) -> Sweep:
    """Read a sweep file and validate every member's case (CaseError naming the key if one is bad)."""
    return parse_sweep(read_input(path, "sweep file"), str(path), base_overrides)


def parse_sweep(text: str, path: str = "sweep.toml", base_overrides: list[str] | None = None) -> Sweep:
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise CaseError(f"{path}: not valid TOML: {e}") from None
    for section in raw:
        if section not in SECTIONS and section not in ("set", "vary"):
            raise CaseError(f"{path}: unknown section [{section}]; valid: [sweep], [set], [vary], [run], [report]")
    tables = {}
    for section, keys in SECTIONS.items():
        table = raw.get(section, {})
        if not isinstance(table, dict):
            raise CaseError(f"{path}: [{section}] must be a table")
        for key, value in table.items():
            if key not in keys:
                raise CaseError(f"{path}: [{section}] has no key {key!r}; valid: {', '.join(keys)}")
            kind = keys[key]
            ok = isinstance(value, kind) and not (kind is int and isinstance(value, bool))
            if kind is float and isinstance(value, int) and not isinstance(value, bool):
                value, ok = float(value), True
            if kind is str and key == "scheduler" and isinstance(value, bool):
                ok = False
            if not ok:
                raise CaseError(f"{path}: [{section}] {key} must be a {kind.__name__}, got {value!r}")
            table[key] = value
        tables[section] = table
    head = tables["sweep"]
    if "base" not in head:
        raise CaseError(f"{path}: [sweep] base is required: the base case file, relative to the sweep file")
    base = Path(head["base"])
    if not base.is_absolute():
        base = Path(path).parent / base
    mode = head.get("mode", "product")
    if mode not in MODES:
        raise CaseError(f"{path}: [sweep] mode must be one of {' | '.join(MODES)}, got {mode!r}")
    settings = _flatten(raw.get("set", {}), "set", path)
    vary = {key: _values(key, value, path) for key, value in _flatten(raw.get("vary", {}), "vary", path).items()}
    if not vary:
        raise CaseError(f"{path}: [vary] names no key: give at least one key and its values")
    run = tables["run"]
    if run.get("parallel", 1) < 1:
        raise CaseError(f"{path}: [run] parallel = {run['parallel']} must be at least 1")
    if run.get("checkpoint_every", DEFAULT_CHECKPOINT_EVERY) < 0:
        raise CaseError(f"{path}: [run] checkpoint_every = {run['checkpoint_every']} must be 0 (off) or more")
    if run.get("workers", 1) < 1:
        raise CaseError(f"{path}: [run] workers = {run['workers']} must be at least 1")
    sweep = Sweep(name=head.get("name", Path(path).stem), path=path, text=text, base=str(base), mode=mode,
                  set=settings, vary=vary, run=run, report=tables["report"], description=head.get("description", ""))
    sweep.members = _members(sweep, list(base_overrides or []))
    return sweep


def _flatten(table: dict, section: str, path: str, prefix: str = "") -> dict:
    """{"a.b": v} from quoted dotted keys and from nested tables alike."""
    out = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict) and not ({"from", "to"} <= set(value)):
            out.update(_flatten(value, section, path, name + "."))
        else:
            if name.count(".") != 1:
                raise CaseError(f"{path}: [{section}] {name!r} is not a case key (section.key, e.g. "
                                "\"wavemaker.period\")")
            out[name] = value
    return out


def _values(key: str, value, path: str) -> list:
    """A list of values, or a range {from, to, count} (count values, both ends included) or {from, to, step}."""
    where = f"{path}: [vary] {key}"
    if isinstance(value, list):
        if not value:
            raise CaseError(f"{where} is an empty list: give at least one value")
        return value
    if isinstance(value, dict):
        unknown = set(value) - {"from", "to", "count", "step"}
        if unknown:
            raise CaseError(f"{where}: a range takes from, to and count or step, not {', '.join(sorted(unknown))}")
        try:
            lo, hi = float(value["from"]), float(value["to"])
        except (KeyError, TypeError, ValueError):
            raise CaseError(f"{where}: a range needs numbers from and to") from None
        if ("count" in value) == ("step" in value):
            raise CaseError(f"{where}: give a range either count or step")
        if "count" in value:
            n = value["count"]
            if not isinstance(n, int) or isinstance(n, bool) or n < 1:
                raise CaseError(f"{where}: count must be a whole number >= 1, got {n!r}")
            if n == 1:
                return [lo]
            return [round(lo + (hi - lo) * k / (n - 1), 12) for k in range(n)]
        step = value["step"]
        if not isinstance(step, (int, float)) or isinstance(step, bool) or step <= 0 or hi < lo:
            raise CaseError(f"{where}: step must be > 0 with from <= to, got step {step!r}")
        n = int(math.floor((hi - lo) / step + 1e-9)) + 1
        return [round(lo + k * step, 12) for k in range(n)]
    return [value]


def toml_value(value) -> str:
    """A value as `--set KEY=VALUE` reads it."""
    return json.dumps(value)


def _members(sweep: Sweep, base_overrides: list[str]) -> list[Member]:
    keys = list(sweep.vary)
    if sweep.mode == "zip":
        lengths = {key: len(values) for key, values in sweep.vary.items()}
        if len(set(lengths.values())) > 1:
            raise CaseError(f"{sweep.path}: mode = 'zip' needs as many values for every varied key, got "
                            + ", ".join(f"{k}: {n}" for k, n in lengths.items()))
        combos = list(zip(*sweep.vary.values()))
    else:
        combos = list(itertools.product(*sweep.vary.values()))
    fixed = base_overrides + [f"{key}={toml_value(value)}" for key, value in sweep.set.items()]
    members = []
    for index, combo in enumerate(combos):
        values = dict(zip(keys, combo))
        label = "_".join(f"{key}={_label(value)}" for key, value in values.items())
        overrides = fixed + [f"{key}={toml_value(value)}" for key, value in values.items()]
        overrides.append(f"case.name={toml_value(f'{sweep.name}_{index:03d}')}")
        members.append(Member(index, values, f"{index:03d}_{label}"[:120], overrides))
    return members


def _label(value) -> str:
    text = f"{value:g}" if isinstance(value, float) else str(value)
    return "".join(c if c.isalnum() or c in ".-+" else "-" for c in text)


def validate_members(sweep: Sweep, log=print) -> None:
    """Every member's case loads and passes the checks a solver makes before running (CaseError naming the member
    and the key): nothing has been written when it fails."""
    from .physics.solver import check_case

    for m in sweep.members:
        try:
            case = sweep.member_case(m)
            check_case(case)
        except CaseError as e:
            raise CaseError(f"sweep {sweep.name}, member {m.index} ({m.folder}): {e}") from None
        m.end_time = case.time.end
    log(f"mps-warp: sweep {sweep.name}: {len(sweep.members)} members validated "
        f"({', '.join(f'{k}: {len(v)} values' for k, v in sweep.vary.items())}, mode {sweep.mode})")


# -- running it --------------------------------------------------------------------------------------------------
def parse_member_list(text: str, count: int) -> list[int]:
    """'2,3' or '0-3' or '0-1,6' -> the member indices; CaseError naming --members and the valid range."""
    out: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        m = re.fullmatch(r"(\d+)(?:-(\d+))?", part)
        if not m:
            raise CaseError(f"--members {text!r}: expected indices such as 2,3 or 0-3 (members 0-{count - 1})")
        low, high = int(m.group(1)), int(m.group(2) or m.group(1))
        if low > high or high >= count:
            raise CaseError(f"--members {text!r}: {part} is not within the sweep's members 0-{count - 1}")
        out.extend(i for i in range(low, high + 1) if i not in out)
    return out


def run_sweep(sweep: Sweep, out: str | Path | None = None, device: str | None = None, parallel: int | None = None,
              dask: bool | None = None, scheduler: str | None = None, workers: int | None = None,
              progress: bool = True, log=print, members: str | None = None) -> list[dict]:
    """Validate every member, then run them into OUT (default runs/<sweep name>); the table's rows. `members`
    ('2,3', '0-3'): run only those now (the manifest holds them all; `restart_sweep` runs the rest)."""
    validate_members(sweep, log)
    only = parse_member_list(members, len(sweep.members)) if members is not None else None
    folder = Path(out) if out is not None else Path("runs") / sweep.name
    from .io.run import usable_folder

    usable_folder(folder, "--out" if out is not None else "the sweep's folder")
    if (folder / MANIFEST).exists():
        raise CaseError(f"{str(folder)!r} already holds a sweep ({MANIFEST}): continue it with "
                        f"mps-warp sweep --restart {folder}, or give another --out")
    options = _options(sweep, device, parallel, dask, scheduler, workers)
    start_folder(sweep, folder, options)
    return _run(sweep, folder, options, {}, progress, log, only)


def start_folder(sweep: Sweep, folder: Path, options: dict | None = None) -> None:
    """Write the sweep's manifest (every member, its overrides and folder, the run's options: by default the sweep
    file's own [run]), its text and the members' folder."""
    if options is None:
        options = _options(sweep, None, None, None, None, None)
    manifest = {"name": sweep.name, "path": sweep.path, "text": sweep.text, "options": options,
                "created": time.strftime("%Y-%m-%dT%H:%M:%S"),
                "members": [{"index": m.index, "values": m.values, "folder": m.folder, "overrides": m.overrides,
                             "end_time": m.end_time} for m in sweep.members]}
    (folder / MEMBERS).mkdir(exist_ok=True)
    (folder / "sweep.toml").write_text(sweep.text)
    write_manifest(folder, manifest)


def restart_sweep(folder: str | Path, device: str | None = None, parallel: int | None = None,
                  dask: bool | None = None, scheduler: str | None = None, workers: int | None = None,
                  progress: bool = True, log=print, members: str | None = None) -> list[dict]:
    """Continue the sweep in `folder`: ended members are kept, the others (or of them those in `members`, e.g.
    '4-7') continue from their checkpoints or start."""
    folder = Path(folder)
    path = folder / MANIFEST
    if not path.exists():
        raise CaseError(f"--restart {str(folder)!r}: no {MANIFEST} there (not a sweep's folder)")
    manifest = json.loads(path.read_text())
    sweep = parse_sweep(manifest["text"], manifest["path"])
    sweep.members = [Member(m["index"], m["values"], m["folder"], m["overrides"], m["end_time"])
                     for m in manifest["members"]]
    only = parse_member_list(members, len(sweep.members)) if members is not None else None
    options = _options(sweep, device, parallel, dask, scheduler, workers, defaults=manifest["options"])
    previous = {int(row["index"]): row for row in read_table(folder)}
    kept = {i: row for i, row in previous.items() if row["status"] in ("complete", "failed")}
    for i, row in kept.items():  # a complete row must still be complete on disk
        if row["status"] == "complete" and not _complete(folder / MEMBERS / sweep.members[i].folder):
            del kept[i]
    log(f"mps-warp: sweep {sweep.name}: restarting; {len(kept)} of {len(sweep.members)} members ended before, "
        "the others continue from their checkpoints")
    return _run(sweep, folder, options, kept, progress, log, only)


def _options(sweep: Sweep, device, parallel, dask, scheduler, workers, defaults: dict | None = None) -> dict:
    d = defaults or {}
    run = sweep.run
    return {"device": device or d.get("device") or run.get("device", "cpu"),
            "parallel": parallel or d.get("parallel") or run.get("parallel", 1),
            "dask": bool(dask if dask is not None else d.get("dask", run.get("dask", False))) or bool(scheduler),
            "scheduler": scheduler or d.get("scheduler") or run.get("scheduler", ""),
            "workers": workers or d.get("workers") or run.get("workers", 0),
            "checkpoint_every": run.get("checkpoint_every", DEFAULT_CHECKPOINT_EVERY)}


def _complete(member_folder: Path) -> bool:
    from .io.results import read_results

    try:
        return read_results(member_folder).complete
    except CaseError:
        return False


def member_spec(sweep: Sweep, folder: Path, member: Member, options: dict) -> dict:
    """What a worker needs to run one member (plain data: it travels to Dask workers)."""
    return {"base": sweep.base, "overrides": member.overrides, "folder": str(folder / MEMBERS / member.folder),
            "device": options["device"], "checkpoint_every": options["checkpoint_every"], "index": member.index}


def _run(sweep: Sweep, folder: Path, options: dict, kept: dict, progress: bool, log, only=None) -> list[dict]:
    rows = dict(kept)
    chosen = [m for m in sweep.members if only is None or m.index in only]
    todo = [m for m in chosen if m.index not in rows]
    total = sum(m.end_time or sweep.member_case(m).time.end for m in chosen)
    done_time = sum(m.end_time for m in chosen if m.index in rows)
    bar = _progress_bar(total, progress, len(sweep.members))
    state = {"done": len(rows), "failed": sum(1 for r in rows.values() if r["status"] != "complete")}

    def advance(seconds: float) -> None:
        if bar is not None:
            bar.update(seconds)

    def record(index: int, row: dict) -> None:
        rows[index] = row
        state["done"] += 1
        state["failed"] += row["status"] != "complete"
        write_table(folder, list(sweep.vary), rows)
        if bar is not None:
            bar.set_postfix_str(f"members {state['done']}/{len(sweep.members)}, failed {state['failed']}",
                                refresh=True)
        if row["status"] != "complete":
            log(f"mps-warp: sweep {sweep.name}: member {index} ({sweep.members[index].folder}) {row['status']}: "
                f"{row['message']}")

    advance(done_time)
    write_table(folder, list(sweep.vary), rows)
    try:
        if options["dask"]:
            _run_dask(sweep, folder, options, todo, record, advance, log)
        else:
            _run_here(sweep, folder, options, todo, record, advance)
    finally:
        if bar is not None:
            bar.close()
    write_table(folder, list(sweep.vary), rows)
    complete = sum(1 for r in rows.values() if r["status"] == "complete")
    log(f"mps-warp: sweep {sweep.name}: {complete} of {len(sweep.members)} members complete; table: "
        f"{folder / TABLE}")
    left = [m.index for m in sweep.members if m.index not in rows]
    if left:
        log(f"mps-warp: sweep {sweep.name}: members {', '.join(map(str, left))} not run yet: mps-warp sweep "
            f"--restart {folder}")
    return [rows[i] for i in sorted(rows)]


def _run_here(sweep: Sweep, folder: Path, options: dict, todo: list[Member], record, advance) -> None:
    """The members in this process, `parallel` at a time on the device, each on a stream of its own."""
    from .io.ensemble import new_stream, run_together

    quiet = lambda *args, **kwargs: None  # noqa: E731 - the members' banners would drown the sweep's bar
    parallel = max(1, int(options["parallel"]))
    for start in range(0, len(todo), parallel):
        group = todo[start : start + parallel]
        runs, members = [], []
        for m in group:
            spec = member_spec(sweep, folder, m, options)
            try:
                runs.append(make_run(spec, quiet, stream=new_stream(options["device"])))
                members.append(m)
            except CaseError as e:
                record(m.index, _row(m, "failed", str(e)))

        def on_step(run, info) -> None:
            advance(info.dt)

        def on_done(run, outcome) -> None:
            m = members[runs.index(run)]
            record(m.index, _row(m, outcome.status, outcome.message, outcome.wall_time, outcome.steps,
                                 outcome.particle_steps_per_second, str(run.device), Path(run.folder)))

        run_together(runs, on_step, on_done)


def make_run(spec: dict, log, stream=None):
    """The member's Run: continued from its checkpoint if it has one, else from the start."""
    from .io.checkpoint import NAME, read_checkpoint
    from .io.run import Run

    folder = Path(spec["folder"])
    if (folder / NAME).exists():
        case, attrs, state = read_checkpoint(folder)
        return Run(case, spec["device"], folder, spec["checkpoint_every"], (attrs, state), log, stream=stream)
    case = load_case(spec["base"], spec["overrides"])
    return Run(case, spec["device"], folder, spec["checkpoint_every"], None, log, stream=stream)


def run_member(spec: dict) -> dict:
    """One member to its end in this process (a Dask task): its outcome as a table row's fields. A blow-up is an
    outcome, not an exception (running it again would blow up the same way); a worker that dies is retried by Dask
    and continues from the member's checkpoint."""
    device = spec["device"]
    if device == "cuda":
        device = _worker_gpu()
    spec = dict(spec, device=device)
    from .errors import SimulationError

    quiet = lambda *args, **kwargs: None  # noqa: E731
    try:
        run = make_run(spec, quiet)
        run.start()
        while not run.done:
            run.step()
        summary = run.finish()
    except SimulationError as e:
        return {"status": "failed", "message": str(e), "device": device}
    except CaseError as e:
        return {"status": "failed", "message": str(e), "device": device}
    return {"status": "complete", "message": "", "wall_time": summary.wall_time, "steps": summary.steps,
            "particle_steps_per_second": summary.particle_steps_per_second, "device": device}


def _worker_gpu() -> str:
    """A Dask worker's GPU: dask-cuda shows each worker its own GPU as cuda:0; a plain LocalCluster's workers
    (named 0, 1, ...) take the GPUs in turn."""
    import warp as wp

    count = wp.get_cuda_device_count()
    if count <= 1 or "CUDA_VISIBLE_DEVICES" in os.environ:
        return "cuda:0"
    try:
        from distributed import get_worker

        name = get_worker().name
        return f"cuda:{int(name) % count}"
    except (ImportError, ValueError, TypeError):
        return "cuda:0"


def _run_dask(sweep: Sweep, folder: Path, options: dict, todo: list[Member], record, advance, log) -> None:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise CaseError("--dask needs Dask's distributed scheduler: pip install \"mps-warp[sweep]\" (or run the "
                        "sweep without --dask, in this process)") from None
    cluster = None
    if options["scheduler"]:
        client = Client(options["scheduler"])
        log(f"mps-warp: sweep {sweep.name}: submitting {len(todo)} members to the Dask scheduler at "
            f"{options['scheduler']}")
    else:
        cluster = local_cluster(options["device"], options["workers"])
        client = Client(cluster)
        log(f"mps-warp: sweep {sweep.name}: {len(todo)} members on a local Dask cluster of "
            f"{len(client.scheduler_info()['workers'])} workers ({client.dashboard_link})")
    try:
        futures = {client.submit(run_member, member_spec(sweep, folder, m, options), key=f"{sweep.name}-{m.index}",
                                 retries=2, pure=False): m for m in todo}
        for future in as_completed(futures):
            m = futures[future]
            try:
                out = future.result()
            except Exception as e:  # noqa: BLE001 - the worker's error, recorded for the member
                out = {"status": "error", "message": f"{type(e).__name__}: {e}"}
            record(m.index, _row(m, out["status"], out.get("message", ""), out.get("wall_time", 0.0),
                                 out.get("steps", 0), out.get("particle_steps_per_second", 0.0),
                                 out.get("device", options["device"]), folder / MEMBERS / m.folder))
            advance(m.end_time)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def local_cluster(device: str, workers: int = 0):
    """A Dask cluster on this machine: one worker per GPU (dask-cuda's LocalCUDACluster where installed, else a
    LocalCluster of one worker per GPU) for a CUDA device, else `workers` CPU workers (default: one per core, at most
    the machine's cores); each worker runs one member at a time."""
    from distributed import LocalCluster

    if str(device).startswith("cuda"):
        import warp as wp

        count = max(1, wp.get_cuda_device_count())
        try:
            from dask_cuda import LocalCUDACluster
        except Exception:  # noqa: BLE001 - not installed, or its CUDA bindings do not load: one worker per GPU
            return LocalCluster(n_workers=workers or count, threads_per_worker=1, processes=True)
        return LocalCUDACluster(n_workers=workers or count, threads_per_worker=1)
    cores = os.cpu_count() or 1
    return LocalCluster(n_workers=workers or cores, threads_per_worker=1, processes=True)


# -- the table ---------------------------------------------------------------------------------------------------
def _row(m: Member, status: str, message: str = "", wall_time: float = 0.0, steps: int = 0,
         pps: float = 0.0, device: str = "", member_folder: Path | None = None) -> dict:
    row = {"index": m.index, "folder": f"{MEMBERS}/{m.folder}", **{k: v for k, v in m.values.items()},
           "status": status, "message": message.replace("\n", " "), "wall_time_s": round(wall_time, 3),
           "steps": steps, "particle_steps_per_second": round(pps, 1), "device": device}
    if member_folder is not None and status == "complete":
        from .analysis.figures import headline
        from .io.results import read_results

        row.update({k: v for k, v in headline(read_results(member_folder)).items()})
    return row


def _progress_bar(total: float, enabled: bool, members: int):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="s", bar_format="{l_bar}{bar}| simulated {n:.2f}/{total:.4g} s of " + str(members)
                + " members [{elapsed}<{remaining}]{postfix}", dynamic_ncols=True)


