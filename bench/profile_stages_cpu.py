"""Where a CPU step goes, by stage, over a whole run of a case (the dam break as shipped by default), one thread.

    python bench/profile_stages_cpu.py [--case cases/dam_break.toml] [--set KEY=VALUE ...] [--steps N]

Three passes over the same steps, each from the case's start with a fresh solver (the kernels loaded once before):

  captured      the step as a run takes it (the solver's launch policy: one CPU graph for the whole step on
                warp-lang >= 1.20, mps_warp/runtime/capture.py), timed per step; the graph's captures and replays
                are counted
  plain         the same with the graph off (every launch through Python), timed per step
  instrumented  plain launches, each stage wrapped (bench/stage_timing.py `instrumented`): wall and thread-CPU time
                per stage and the Warp calls each makes (wp.launch, wp.launch_tiled, recorded launches replayed,
                wp.copy, radix sorts); the split of the plain step
  captured-by-stage  each stage captured in a CPU graph of its own and replayed, timed per stage: the split of the
                captured step (the whole step's graph, cut at the stages' boundaries)

Then the cost of one launch with nothing to do: an empty kernel through wp.launch (1 and 8 arguments), a recorded
launch (`Launch.launch`), and the same launches replayed from a CPU graph. The split is grouped as bench/bench_step.py
groups it (neighbours, density+surface, PPE assembly, CG, rest). Times are wall (perf_counter) and the thread's CPU
time (time.thread_time, which other processes on a loaded machine do not lengthen), with the garbage collector's
passes counted and timed.
"""

from __future__ import annotations

import argparse
import gc
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import warp as wp

sys.path.insert(0, str(Path(__file__).resolve().parent))
from stage_timing import instrumented  # noqa: E402

from mps_warp.case import load_case  # noqa: E402
from mps_warp.physics.solver import Solver  # noqa: E402
from mps_warp.runtime.capture import graphs_supported  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
GROUPS = {"neighbours": "neighbours", "density": "density+surface", "surface": "density+surface",
          "pressure_assembly": "PPE assembly", "divergence": "PPE assembly", "pressure_solve": "CG"}
COLUMNS = ["neighbours", "density+surface", "PPE assembly", "CG", "rest"]


class GcClock:
    """Counts and times the garbage collector's passes (gc.callbacks)."""

    def __init__(self):
        self.passes = [0, 0, 0]
        self.seconds = 0.0
        self._t0 = None
        gc.callbacks.append(self)

    def __call__(self, phase, info):
        if phase == "start":
            self._t0 = time.perf_counter()
        elif self._t0 is not None:
            self.seconds += time.perf_counter() - self._t0
            self.passes[info["generation"]] += 1
            self._t0 = None

    def snapshot(self):
        return list(self.passes), self.seconds


class CallCounter:
    """Counts the Warp calls a step makes from Python, by kind, while `active`."""

    KINDS = ("launch", "launch_tiled", "recorded", "copy", "radix_sort", "capture_launch")

    def __init__(self):
        self.counts = dict.fromkeys(self.KINDS, 0)
        self.active = False
        ctx = sys.modules["warp._src.context"] if "warp._src.context" in sys.modules else None
        self._patch(wp, "launch", "launch", skip_recorded=True)
        self._patch(wp, "launch_tiled", "launch_tiled", skip_recorded=True)
        self._patch(wp, "copy", "copy")
        self._patch(wp, "capture_launch", "capture_launch")
        self._patch(wp.utils, "radix_sort_pairs", "radix_sort")
        launch_cls = getattr(ctx, "Launch", None) if ctx is not None else None
        if launch_cls is None:
            import warp.context as ctx2  # older layouts

            launch_cls = ctx2.Launch
        original = launch_cls.launch
        counter = self

        def recorded(self_, *a, **k):
            if counter.active:
                counter.counts["recorded"] += 1
            return original(self_, *a, **k)

        launch_cls.launch = recorded

    def _patch(self, module, name, kind, skip_recorded=False):
        original = getattr(module, name)
        counter = self

        def wrapper(*a, **k):
            if counter.active and not (skip_recorded and k.get("record_cmd")):
                counter.counts[kind] += 1
            return original(*a, **k)

        setattr(module, name, wrapper)

    def total(self) -> int:
        return sum(v for k, v in self.counts.items() if k != "capture_launch")


def run_pass(case, device, steps, capture, counter, gcc, hook=None):
    """A fresh solver stepped `steps` times (or to the end): per-step wall and thread-CPU seconds, CG iterations."""
    s = Solver(case, device, capture=capture)
    if callable(hook) and isinstance(hook, type):
        hook = hook(counter, s)
    walls, cpus, its, dts = [], [], [], []
    gc0 = gcc.snapshot()
    counter.counts = dict.fromkeys(counter.KINDS, 0)
    counter.active = True
    captures = 0
    last_graph = None
    context = instrumented(s, hook) if hook is not None else None
    if context is not None:
        context.__enter__()
    try:
        while (steps is None and not s.clock.done) or (steps is not None and len(walls) < steps):
            t0, c0 = time.perf_counter(), time.thread_time()
            info = s.step()
            walls.append(time.perf_counter() - t0)
            cpus.append(time.thread_time() - c0)
            its.append(info.cg_iterations)
            dts.append(info.dt)
            g = s.runner.graph.graph
            if g is not None and g is not last_graph:
                captures += 1
                last_graph = g
    finally:
        counter.active = False
        if context is not None:
            context.__exit__(None, None, None)
    gc1 = gcc.snapshot()
    calls = dict(counter.counts)
    return {"solver": s, "hook": hook, "wall": np.array(walls), "cpu": np.array(cpus), "its": np.array(its), "dt": np.array(dts),
            "calls": calls, "captures": captures,
            "gc_passes": [b - a for a, b in zip(gc0[0], gc1[0])], "gc_seconds": gc1[1] - gc0[1]}


class StageHook:
    """hook(name, fn, dt, device) for `instrumented`: wall, thread-CPU time and Warp calls per stage."""

    def __init__(self, counter):
        self.counter = counter
        self.wall: dict[str, float] = {}
        self.cpu: dict[str, float] = {}
        self.calls: dict[str, int] = {}

    def __call__(self, name, fn, dt, device):
        before = self.counter.total()
        t0, c0 = time.perf_counter(), time.thread_time()
        fn(dt)
        wp.synchronize_device(device)
        self.wall[name] = self.wall.get(name, 0.0) + time.perf_counter() - t0
        self.cpu[name] = self.cpu.get(name, 0.0) + time.thread_time() - c0
        self.calls[name] = self.calls.get(name, 0) + self.counter.total() - before


class CapturedStageHook(StageHook):
    """hook for `instrumented` that captures each stage in a CPU graph of its own (as the step's graph is made: run
    plainly once with a key, captured the next time with the same key, replayed from then on) and times the
    replays: the stage split of the captured step, without Python's per-launch work."""

    def __init__(self, counter, solver):
        super().__init__(counter)
        self.solver = solver
        self.graphs: dict[str, tuple] = {}
        self.seen: dict[str, tuple] = {}
        self.captures = 0
        self.replays: dict[str, int] = {}

    def __call__(self, name, fn, dt, device):
        key = self.solver.runner.graph.key(dt)
        graph = self.graphs.get(name)
        if graph is None or graph[0] != key:
            if self.seen.get(name) != key:
                self.seen[name] = key
                return StageHook.__call__(self, name + " (plain)", fn, dt, device)
            with wp.ScopedCapture(device=device) as capture:
                fn(dt)
            self.graphs[name] = graph = (key, capture.graph)
            self.captures += 1
        self.replays[name] = self.replays.get(name, 0) + 1
        return StageHook.__call__(self, name, lambda _dt: wp.capture_launch(graph[1]), dt, device)


@wp.kernel
def _empty1(a: wp.array(dtype=float)):
    pass


@wp.kernel
def _empty8(a: wp.array(dtype=float), b: wp.array(dtype=float), c: wp.array(dtype=float), d: wp.array(dtype=int),
            e: wp.array(dtype=wp.vec3), f: float, g: int, h: float):
    pass


def launch_overhead(device, n: int, repeats: int = 2000) -> dict:
    """Microseconds per launch of an empty kernel over n threads: wp.launch with 1 and 8 arguments, a recorded
    launch, and each replayed from a CPU graph (median of 5 batches of `repeats`)."""
    a, b, c = (wp.zeros(n, dtype=float, device=device) for _ in range(3))
    d = wp.zeros(n, dtype=int, device=device)
    e = wp.zeros(n, dtype=wp.vec3, device=device)
    args8 = [a, b, c, d, e, 1.0, 2, 3.0]
    wp.launch(_empty1, dim=n, inputs=[a], device=device)
    wp.launch(_empty8, dim=n, inputs=args8, device=device)
    rec = wp.launch(_empty8, dim=n, inputs=args8, device=device, record_cmd=True)

    def batches(fn):
        out = []
        for _ in range(5):
            t0 = time.perf_counter()
            for _ in range(repeats):
                fn()
            out.append((time.perf_counter() - t0) / repeats * 1e6)
        return statistics.median(out)

    result = {
        "wp.launch, 1 argument": batches(lambda: wp.launch(_empty1, dim=n, inputs=[a], device=device)),
        "wp.launch, 8 arguments": batches(lambda: wp.launch(_empty8, dim=n, inputs=args8, device=device)),
        "recorded launch (Launch.launch), 8 arguments": batches(rec.launch),
    }
    if graphs_supported(device):
        with wp.ScopedCapture(device=device) as cap:
            for _ in range(repeats):
                wp.launch(_empty8, dim=n, inputs=args8, device=device)
        wp.capture_launch(cap.graph)
        times = []
        for _ in range(5):
            t0 = time.perf_counter()
            wp.capture_launch(cap.graph)
            times.append((time.perf_counter() - t0) / repeats * 1e6)
        result["replayed from a CPU graph, 8 arguments"] = statistics.median(times)
    return result


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--case", default=str(ROOT / "cases" / "dam_break.toml"))
    p.add_argument("--set", dest="overrides", action="append", default=[])
    p.add_argument("--steps", type=int, default=None, help="steps of each pass (default: the whole run)")
    p.add_argument("--passes", default="captured,plain,instrumented,captured-by-stage")
    args = p.parse_args(argv)
    wp.init()
    device = wp.get_device("cpu")
    case = load_case(args.case, args.overrides + ["output.vtk=false"])
    counter = CallCounter()
    gcc = GcClock()
    print(f"{case.case.name}: warp-lang {wp.config.version}, CPU graphs: {graphs_supported(device)}, "
          f"load average {os.getloadavg()[0]:.2f}", flush=True)
    warm = Solver(case, device)  # the kernels loaded (compiled if the cache is cold) outside the passes
    t0 = time.perf_counter()
    for _ in range(3):
        warm.step()
    print(f"warm-up (kernels loaded, 3 steps): {time.perf_counter() - t0:.2f} s", flush=True)
    del warm
    results = {}
    hook = StageHook(counter)
    for name in [s.strip() for s in args.passes.split(",")]:
        load = os.getloadavg()[0]
        hooks = {"instrumented": hook, "captured-by-stage": CapturedStageHook}
        r = run_pass(case, device, args.steps, capture=(name == "captured"), counter=counter, gcc=gcc,
                     hook=hooks.get(name))
        r["load"] = load
        results[name] = r
        n = len(r["wall"])
        print(f"{name:12s}: {n} steps, {r['wall'].sum():.2f} s wall ({1e3 * r['wall'].mean():.2f} ms/step, median "
              f"{1e3 * np.median(r['wall']):.2f}), {r['cpu'].sum():.2f} s thread CPU ({1e3 * r['cpu'].mean():.2f} "
              f"ms/step); CG {r['its'].mean():.1f} iterations/step (min {r['its'].min()}, max {r['its'].max()}); "
              f"Warp calls from Python {sum(v for k, v in r['calls'].items() if k != 'capture_launch') / n:.1f}/step "
              f"{ {k: round(v / n, 1) for k, v in r['calls'].items() if v} }; graph captures {r['captures']}; "
              f"gc passes {r['gc_passes']} ({1e3 * r['gc_seconds']:.1f} ms); load before {load:.2f}", flush=True)
    first = next(iter(results.values()))
    out = ["", f"## {case.case.name}: {len(first['wall'])} steps, {first['solver'].particles.count:,} particles, CPU, "
           f"one thread, warp-lang {wp.config.version}", ""]
    out += ["| pass | ms/step wall | ms/step thread CPU | CG it/step | Warp calls/step from Python | graph captures | "
            "gc passes (0/1/2) | load |", "|---|---|---|---|---|---|---|---|"]
    for name, r in results.items():
        n = len(r["wall"])
        calls = sum(v for k, v in r["calls"].items() if k != "capture_launch") / n
        captures = r["captures"] if name != "captured-by-stage" else r["hook"].captures
        out.append(f"| {name} | {1e3 * r['wall'].mean():.2f} | {1e3 * r['cpu'].mean():.2f} | {r['its'].mean():.1f} | "
                   f"{calls:.1f} | {captures} | {'/'.join(map(str, r['gc_passes']))} | {r['load']:.2f} |")
    over = launch_overhead(device, first["solver"].particles.count)
    cost = {"launch": over["wp.launch, 8 arguments"], "launch_tiled": over["wp.launch, 8 arguments"],
            "recorded": over["recorded launch (Launch.launch), 8 arguments"]}
    plain, cap = results.get("instrumented"), results.get("captured-by-stage")
    if plain is not None or cap is not None:
        names = list((plain or cap)["hook"].wall)
        names = [k for k in names if not k.endswith(" (plain)")]
        out += ["", "Stage split: 'plain' = the instrumented pass (every launch through Python, a synchronisation "
                "around each stage); 'captured' = each stage replayed from a CPU graph of its own (the steps before "
                "a stage's capture left out). CPU = the thread's CPU time.", "",
                "| stage | plain ms/step wall | plain ms/step CPU | plain share | Warp calls/step (plain) | plain - "
                "captured CPU, ms/step | captured ms/step wall | captured ms/step CPU | captured share |",
                "|---|---|---|---|---|---|---|---|---|"]
        rows = {}
        for k in names:
            row = [0.0] * 6
            if plain is not None:
                h, n = plain["hook"], len(plain["wall"])
                row[0], row[1], row[2] = h.wall.get(k, 0) / n, h.cpu.get(k, 0) / n, h.calls.get(k, 0) / n
            if cap is not None:
                h = cap["hook"]
                replays = max(1, h.replays.get(k, 0))
                row[3], row[4] = h.wall.get(k, 0) / replays, h.cpu.get(k, 0) / replays
            rows[k] = row
        tp = sum(r[1] for r in rows.values()) or 1.0
        tc = sum(r[4] for r in rows.values()) or 1.0

        def line(label, r):
            return (f"| {label} | {1e3 * r[0]:.3f} | {1e3 * r[1]:.3f} | {100 * r[1] / tp:.1f} % | {r[2]:.1f} | "
                    f"{1e3 * (r[1] - r[4]):.3f} | {1e3 * r[3]:.3f} | {1e3 * r[4]:.3f} | {100 * r[4] / tc:.1f} % |")

        groups = {c: [0.0] * 6 for c in COLUMNS}
        for k, r in rows.items():
            out.append(line(k, r))
            g = groups[GROUPS.get(k, "rest")]
            for i in range(6):
                g[i] += r[i]
        out += ["", "By group (as bench/bench_step.py groups the stages):", "",
                out[-len(rows) - 2], out[-len(rows) - 1]]
        for c, g in groups.items():
            out.append(line(c, g))
        total = [sum(r[i] for r in rows.values()) for i in range(6)]
        out.append(line("sum of stages", total))
    out += ["", f"Empty-kernel launch on the CPU, {first['solver'].particles.count:,} threads (us per launch):", ""]
    out += [f"- {k}: {v:.2f} us" for k, v in over.items()]
    if plain is not None:
        n = len(plain["wall"])
        kinds = {k: v / n for k, v in plain["calls"].items() if v}
        est = sum(cost.get(k, 0.0) * v for k, v in kinds.items()) * 1e-3
        out += ["", f"Warp calls a plain step makes from Python: {', '.join(f'{k} {v:.1f}' for k, v in kinds.items())}; "
                f"at the empty launches' cost (wp.launch and launch_tiled {cost['launch']:.1f} us, recorded "
                f"{cost['recorded']:.1f} us; copies and sorts not counted) {est:.2f} ms/step"]
        if "captured" in results:
            c = results["captured"]
            out.append(f"Plain step - captured step (thread CPU): {1e3 * (plain['cpu'].mean() - c['cpu'].mean()):.2f} "
                       f"ms/step ({1e3 * plain['cpu'].mean():.2f} - {1e3 * c['cpu'].mean():.2f})")
    r = plain or first
    its = r["its"]
    out += ["", f"CG iterations a step: mean {its.mean():.1f}, median {np.median(its):.0f}, min {its.min()}, "
            f"max {its.max()}; dt mean {1e3 * r['dt'].mean():.4f} ms"]
    print("\n".join(out))


if __name__ == "__main__":
    main()
