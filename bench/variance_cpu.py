"""Run-to-run spread of identical CPU runs, and what goes with it: N runs of a case with VTK as shipped, then N with
output.vtk = false, back to back, each a fresh `mps-warp run` process.

    python bench/variance_cpu.py [--case cases/dam_break.toml] [--runs 5] [--cold-cache]

For each run: the 1-minute load average before it; its wall time (the process's, and the run's own, from its
summary line: the steps and their output, after start-up); the process's CPU time (user, sys, from wait4) and its
share of one core; context switches (voluntary, involuntary); the machine's CPU time over the run from /proc/stat
(busy, all processes, and steal: time the hypervisor gave to others), less ours: what other processes took; the
kernel modules compiled in the run (new entries of Warp's kernel cache); and from results.h5 the steps' own times
(steps/wall_time), their median and the slowest 1 % (a run slowed throughout by sharing the cores has a slower
median; one slowed by a compile or a frame has a few slow steps). --cold-cache adds a first run with an empty
kernel cache (WARP_CACHE_PATH in a temp folder): what a run costs that compiles every kernel. Before each run a
fixed piece of pure-Python work is timed in CPU time (calibration): the core's own speed (clock, the host's other
tenants), apart from this machine's other processes.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
HZ = os.sysconf("SC_CLK_TCK")


def proc_stat() -> tuple[float, float, float]:
    """(busy, idle, steal) seconds of all CPUs since boot."""
    with open("/proc/stat") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    user, nice, system, idle, iowait, irq, softirq, steal = v[:8]
    return (user + nice + system + irq + softirq) / HZ, (idle + iowait) / HZ, steal / HZ


def calibrate() -> float:
    """CPU-seconds of a fixed piece of pure-Python work (the best of 3): the core's speed as this process sees it,
    which a slower clock or a busy sibling on the host would lengthen while other processes here would not."""
    best = float("inf")
    for _ in range(3):
        c0 = time.thread_time()
        total = 0
        for i in range(1_000_000):
            total += i * i
        best = min(best, time.thread_time() - c0)
    return best


def cache_entries(cache: Path) -> set[str]:
    return set(os.listdir(cache)) if cache.exists() else set()


def warp_cache_dir(env) -> Path:
    code = "import warp as wp; wp.config.quiet = True; wp.init(); print(wp.config.kernel_cache_dir)"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True).stdout
    return Path(out.strip().splitlines()[-1])


def one_run(case: Path, vtk: bool, work: Path, tag: str, env) -> dict:
    out = work / tag
    shutil.rmtree(out, ignore_errors=True)
    exe = Path(sys.executable).with_name("mps-warp")
    cmd = ([str(exe)] if exe.exists() else [sys.executable, "-m", "mps_warp"]) + [
        "run", str(case), "--no-progress", "--device", "cpu", "--out", str(out)]
    if not vtk:
        cmd += ["--set", "output.vtk=false"]
    cache = warp_cache_dir(env)
    before_cache = cache_entries(cache)
    speed = calibrate()
    load = os.getloadavg()[0]
    s0 = proc_stat()
    t0 = time.perf_counter()
    with open(work / f"{tag}.log", "w") as log:
        proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)
        _, status, ru = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    s1 = proc_stat()
    text = (work / f"{tag}.log").read_text()
    if os.waitstatus_to_exitcode(status) != 0:
        raise RuntimeError(f"{tag} failed:\n{text[-2000:]}")
    m = re.search(r"([\d,]+) steps to t = \S+ s on \S+ in ([\d.]+) s wall time", text)
    import h5py

    with h5py.File(out / "results.h5", "r") as f:
        w = np.asarray(f["steps/wall_time"])
    per_step = np.diff(w)  # steps 2 on; the first (w[0]) holds the solver's start: the kernels' load, frame 0
    cpu = ru.ru_utime + ru.ru_stime
    busy = s1[0] - s0[0]
    frames = len(list(out.glob("frames/*.vtp")))
    r = {"tag": tag, "vtk": vtk, "calibration_ms": 1e3 * speed, "load": load, "wall": wall, "loop": float(m.group(2)), "steps": int(m.group(1).replace(",", "")),
         "user": ru.ru_utime, "sys": ru.ru_stime, "cpu": cpu, "nvcsw": ru.ru_nvcsw, "nivcsw": ru.ru_nivcsw,
         "maxrss_mb": ru.ru_maxrss / 1024, "machine_busy": busy, "others": busy - cpu, "steal": s1[2] - s0[2],
         "compiled": len(cache_entries(cache) - before_cache), "frames": frames,
         "step_median_ms": 1e3 * float(np.median(per_step)), "step_p99_ms": 1e3 * float(np.percentile(per_step, 99)),
         "first_step_s": float(w[0]) if len(w) else float("nan")}
    shutil.rmtree(out, ignore_errors=True)
    return r


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--case", type=Path, default=ROOT / "cases" / "dam_break.toml")
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--cold-cache", action="store_true")
    p.add_argument("--order", default="vtk,novtk", help="vtk,novtk (N of each back to back) or alternate")
    args = p.parse_args(argv)
    work = Path(tempfile.mkdtemp(prefix="variance_cpu_"))
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    plan = []
    if args.cold_cache:
        cold = dict(env, WARP_CACHE_PATH=str(work / "cold_cache"))
        plan.append(("cold cache, no VTK", False, cold))
    if args.order == "alternate":
        for k in range(args.runs):
            plan += [(f"VTK {k + 1}", True, env), (f"no VTK {k + 1}", False, env)]
    else:
        plan += [(f"VTK {k + 1}", True, env) for k in range(args.runs)]
        plan += [(f"no VTK {k + 1}", False, env) for k in range(args.runs)]
    rows = []
    print(f"{args.case.name}: {len(plan)} runs; CPU MHz {cpu_mhz()}", flush=True)
    for k, (label, vtk, e) in enumerate(plan):
        r = one_run(args.case, vtk, work, f"run{k}", e)
        r["label"] = label
        rows.append(r)
        print(f"{label:18s} load {r['load']:.2f} wall {r['wall']:6.2f} s loop {r['loop']:6.2f} s cpu {r['cpu']:6.2f} s "
              f"(user {r['user']:.2f} sys {r['sys']:.2f}) cpu/wall {r['cpu'] / r['wall']:.2f} others "
              f"{r['others']:.1f} s steal {r['steal']:.2f} s nivcsw {r['nivcsw']} compiled {r['compiled']} frames "
              f"{r['frames']} step median {r['step_median_ms']:.2f} ms p99 {r['step_p99_ms']:.2f} ms first step "
              f"{r['first_step_s']:.2f} s calibration {r['calibration_ms']:.1f} ms", flush=True)
    print()
    print("| run | load before | wall s | loop s | CPU s (user+sys) | CPU/wall | others' CPU s | steal s | "
          "invol. switches | modules compiled | step median ms | step p99 ms | first step s | calibration ms |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['label']} | {r['load']:.2f} | {r['wall']:.2f} | {r['loop']:.2f} | {r['cpu']:.2f} | "
              f"{r['cpu'] / r['wall']:.2f} | {r['others']:.1f} | {r['steal']:.2f} | {r['nivcsw']:,} | {r['compiled']} | "
              f"{r['step_median_ms']:.2f} | {r['step_p99_ms']:.2f} | {r['first_step_s']:.2f} | "
              f"{r['calibration_ms']:.1f} |")
    print()
    for name, sel in (("VTK", [r for r in rows if r["vtk"] and "cold" not in r["label"]]),
                      ("no VTK", [r for r in rows if not r["vtk"] and "cold" not in r["label"]])):
        if not sel:
            continue
        loop = [r["loop"] for r in sel]
        cpu = [r["cpu"] for r in sel]
        print(f"{name}: loop {min(loop):.2f}-{max(loop):.2f} s (spread {100 * (max(loop) - min(loop)) / min(loop):.0f} %, "
              f"mean {statistics.mean(loop):.2f}); CPU {min(cpu):.2f}-{max(cpu):.2f} s (spread "
              f"{100 * (max(cpu) - min(cpu)) / min(cpu):.0f} %); load {min(r['load'] for r in sel):.2f}-"
              f"{max(r['load'] for r in sel):.2f}")
    sel = [r for r in rows if "cold" not in r["label"]]
    if len(sel) > 2:
        loop = np.array([r["loop"] for r in sel])
        for key in ("load", "others", "cpu", "calibration_ms"):
            x = np.array([r[key] for r in sel])
            if np.std(x) > 0:
                print(f"correlation of the run's loop time with {key}: {np.corrcoef(x, loop)[0, 1]:+.2f}")
    shutil.rmtree(work, ignore_errors=True)


def cpu_mhz() -> str:
    try:
        return ", ".join(line.split(":")[1].strip() for line in open("/proc/cpuinfo") if line.startswith("cpu MHz"))
    except OSError:
        return "?"


if __name__ == "__main__":
    main()
