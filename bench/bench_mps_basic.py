"""mps-warp against MPS-Basic (the C++ MPS code, github.com/MPS-Basic/MPS-Basic) on the CPU, one thread each, on matched
cases, runs alternated, in one benchmark run.

    python bench/bench_mps_basic.py --mps-basic /path/to/MPS-Basic/build/mps [--rounds 3] [--out bench_mps_basic.md]

MPS-Basic is not part of this repository: build it from its public source (Release, one OpenMP thread at run time)
and pass its binary. This script writes its case folders (settings.yml and input.prof) in a temporary folder from
mps-warp's own particle lattice, so both codes start from the same particles:

  still water  cases/hydrostatic.toml: 0.4 m x 0.4 m of water in a 0.4 m wide tank at l0 = 0.01 m, dt = 1 ms, 1 s,
               2,192 particles (1,600 fluid, 148 wall, 444 dummy)
  dam break    cases/dam_break.toml: a 0.1 m x 0.2 m column in a 0.5 m tank at l0 = 0.005 m to 0.5 s, 1,712
               particles (800 fluid, 228 wall, 684 dummy); mps-warp's step adapts (dt <= 0.5 ms, Courant 0.2),
               MPS-Basic's is fixed: end / --dambreak-steps, the number of steps mps-warp takes (1,129), so both
               take the same number of steps

Each round runs, one after another: MPS-Basic still water, mps-warp still water, MPS-Basic dam break, mps-warp dam
break. Neither writes VTK frames: mps-warp runs with output.vtk = false (its results.h5 only), MPS-Basic with an
output period longer than the run (its initial frame only). Every run is a fresh process; the table gives wall
time, steps, ms a step and particle-steps/s, the process's CPU time (user + sys, which other jobs on the machine do
not lengthen the way they do the wall time), its share of one core (CPU / wall) and the 1-minute load average
before it. mps-warp's own timing (its summary line: the stepping loop with its output, after start-up) is given
beside the process's wall time (which adds Python's start, Warp's init, the kernels' load and the case's build).

What still differs between the two (the physics each code ships with; stated in the output too): the pressure
solve (MPS-Basic: Eigen BiCGSTAB, diagonal preconditioner, Eigen's default tolerance, machine epsilon, on every
particle's row; mps-warp: multigrid-preconditioned CG to |r| / |b| < 1e-6 on fluid and wall rows), the source term
(MPS-Basic: density, relaxation 0.2, compressibility 0.45e-9 1/Pa; mps-warp: mixed, gamma = 0.01), the surface
detection (MPS-Basic: number density < 0.97 n0 and the particle-distribution test; mps-warp: the asymmetry test),
the gradient (MPS-Basic: P_j - P_min; mps-warp: symmetric, P_j + P_i) and neighbour search (MPS-Basic: three
bucket searches a step; mps-warp: one list reused while the skin allows). Radii (3.1 l0 for every operator),
walls (1 wall layer, 3 dummy layers), gravity, viscosity, collision (0.5 l0, restitution 0.2) and the step match.
"""

from __future__ import annotations

import argparse
import datetime
import hashlib
import json
import os
import platform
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
CASES = {"still water": ROOT / "cases" / "hydrostatic.toml", "dam break": ROOT / "cases" / "dam_break.toml"}
KIND_CODE = {"fluid": 1, "wall": 2, "dummy": 3}  # MPS-Basic's ParticleType: Ghost 0, Fluid 1, Wall 2, DummyWall 3
ONE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}

SETTINGS = """# written by mps-warp's bench/bench_mps_basic.py from {toml}
dim: 2
particleDistance: {l0!r}
dt: {dt!r}
endTime: {end!r}
outputPeriod: {period!r}   # longer than the run: the initial frame only
cflCondition: {courant!r}
numPhysicalCores: 1

domainMin: [{lo[0]!r}, {lo[1]!r}, 0.0]
domainMax: [{hi[0]!r}, {hi[1]!r}, 0.0]

defaultDensity: {rho!r}
kinematicViscosity: {nu:.6e}

xyz-input: true
gravity: [{g[0]!r}, {g[1]!r}, 0.0]
gravity-norm: {gnorm!r}
gravity-angle: 0

surfaceDetection-numberDensity-threshold: 0.97
surfaceDetection-particleDistribution: true
surfaceDetection-particleDistribution-threshold: 1.0

pressureCalculationMethod: Implicit
compressibility: 0.45e-09
relaxationCoefficientForPressure: 0.2
soundSpeed: 17.1

collisionDistanceRatio: {collision!r}
coefficientOfRestitution: {restitution!r}

radiusRatioForNumberDensity: {re_n!r}
radiusRatioForGradient: {re_g!r}
radiusRatioForLaplacian: {re_l!r}

particlesPath: ./input.prof
outputVtkInBinary: true
"""


def load_avg() -> float:
    return os.getloadavg()[0]


def write_basic_case(toml: Path, folder: Path, dt: float | None, overrides=()) -> dict:
    """MPS-Basic's settings.yml and input.prof for the mps-warp case file `toml`: the same particles (mps-warp's
    lattice: fluid, wall, dummy), spacing, radii, gravity, viscosity, collision and end time; `dt` for its fixed
    step (None: the case's dt)."""
    from mps_warp.case import load_case
    from mps_warp.scene.particles import build_particles

    case = load_case(str(toml), list(overrides))
    p = build_particles(case)
    names = {code: name for name, code in KIND_CODE.items()}
    from mps_warp.kernels.codes import DUMMY, FLUID, WALL

    code = np.select([p.kind == FLUID, p.kind == WALL, p.kind == DUMMY], [1, 2, 3], 0)
    assert (code > 0).all(), "a particle kind MPS-Basic has no type for"
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "input.prof", "w") as f:
        f.write(f"0\n{p.count}\n")
        for c, (x, y, _) in zip(code, p.x):
            f.write(f"{c} {x:.9g} {y:.9g} 0 0 0 0\n")
    step = dt if dt is not None else case.time.dt
    g = case.physics.gravity
    (folder / "settings.yml").write_text(SETTINGS.format(
        toml=toml.relative_to(ROOT), l0=case.spacing, dt=step, end=case.time.end, period=10.0 * case.time.end,
        courant=case.time.courant, lo=[float(v) for v in p.lower], hi=[float(v) for v in p.upper],
        rho=case.physics.density, nu=case.physics.viscosity, g=[float(v) for v in g],
        gnorm=float(np.hypot(*g)), collision=case.collision.distance, restitution=case.collision.restitution,
        re_n=case.mps.re_density, re_g=case.mps.re_gradient, re_l=case.mps.re_laplacian))
    return {"particles": p.count, "counts": {names[c]: int((code == c).sum()) for c in (1, 2, 3)}, "dt": step,
            "end": case.time.end, "l0": case.spacing}


def timed(cmd, env, stdout, cwd=None) -> dict:
    """Run `cmd` to its end: wall time and the child's CPU time (user + sys), from wait4."""
    load = load_avg()
    t0 = time.perf_counter()
    with open(stdout, "w") as out:
        proc = subprocess.Popen(cmd, env=env, stdout=out, stderr=subprocess.STDOUT, cwd=cwd)
        _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        tail = Path(stdout).read_text()[-2000:]
        raise RuntimeError(f"{' '.join(map(str, cmd))} exited {proc.returncode}:\n{tail}")
    return {"wall": wall, "cpu": usage.ru_utime + usage.ru_stime, "load": load}


def run_basic(binary: Path, folder: Path, work: Path, tag: str) -> dict:
    out = work / f"out_{tag}"
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    log = work / f"{tag}.log"
    env = dict(os.environ, **ONE_THREAD)
    r = timed([str(binary), "--setting", str(folder / "settings.yml"), "--output", str(out)], env, log)
    steps = 0
    for line in Path(log).read_text().splitlines():
        m = re.match(r"(\d+): dt=", line)
        if m:
            steps = int(m.group(1))
    courant = [float(c) for c in re.findall(r"Courant=([\d.]+)", Path(log).read_text())]
    # its start-up (reading the settings and 2,000 particles) takes milliseconds: the process is the run
    r.update(steps=steps, loop=r["wall"], run_wall=r["wall"], run_cpu=r["cpu"],
             courant=max(courant, default=float("nan")))
    shutil.rmtree(out, ignore_errors=True)
    return r


# mps-warp's run in a fresh process through the Python API (mps_warp.api.run, what `mps-warp run` calls), timed
# inside: the run (solver made, kernels loaded, stepped to the end, output written) in wall and process CPU time
# (all threads), apart from Python's start and the imports.
CHILD = """
import json, sys, time
t0, c0 = time.perf_counter(), time.process_time()
import mps_warp.api as mw
case = mw.load_case(sys.argv[1], sys.argv[3:])
t1, c1 = time.perf_counter(), time.process_time()
result = mw.run(case, device="cpu", out=sys.argv[2], progress=False, log=lambda *a, **k: None)
t2, c2 = time.perf_counter(), time.process_time()
s = result.summary
print("RESULT " + json.dumps({"steps": s.steps, "loop": s.wall_time, "run_wall": t2 - t1, "run_cpu": c2 - c1,
                              "import_wall": t1 - t0, "import_cpu": c1 - c0}))
"""


def run_warp(toml: Path, work: Path, tag: str, extra: list[str]) -> dict:
    out = work / f"out_{tag}"
    shutil.rmtree(out, ignore_errors=True)
    log = work / f"{tag}.log"
    env = dict(os.environ, **ONE_THREAD)
    cmd = [sys.executable, "-c", CHILD, str(toml), str(out), "output.vtk=false", *extra]
    r = timed(cmd, env, log)
    text = Path(log).read_text()
    m = re.search(r"^RESULT (.*)$", text, re.M)
    if not m:
        raise RuntimeError(f"no result line in {log}:\n{text[-2000:]}")
    r.update(json.loads(m.group(1)))
    shutil.rmtree(out, ignore_errors=True)
    return r


def versions(binary: Path) -> list[str]:
    import warp as wp

    lines = []
    src = binary.resolve().parent
    while src != src.parent and not (src / ".git").exists():
        src = src.parent
    try:
        commit = subprocess.run(["git", "-C", str(src), "log", "-1", "--format=%h %cs %s"], capture_output=True,
                                text=True).stdout.strip()
    except OSError:
        commit = "?"
    cache = next((d / "CMakeCache.txt" for d in [binary.resolve().parent, *binary.resolve().parents]
                  if (d / "CMakeCache.txt").exists()), None)
    build = compiler = "?"
    eigen = "?"
    if cache is not None:
        text = cache.read_text()
        build = (re.search(r"^CMAKE_BUILD_TYPE:\w+=(.*)$", text, re.M) or [None, "?"])[1]
        cxx = (re.search(r"^CMAKE_CXX_COMPILER:\w+=(.*)$", text, re.M) or [None, ""])[1]
        if cxx:
            compiler = subprocess.run([cxx, "--version"], capture_output=True, text=True).stdout.splitlines()[0]
        eigen_dir = (re.search(r"^FETCHCONTENT_SOURCE_DIR_EIGEN:\w+=(.*)$", text, re.M) or [None, ""])[1]
        for d in [Path(eigen_dir), cache.parent / "_deps" / "eigen-src"]:
            macros = d / "Eigen" / "src" / "Core" / "util" / "Macros.h"
            if macros.exists():
                v = dict(re.findall(r"#define EIGEN_(WORLD|MAJOR|MINOR)_VERSION (\d+)", macros.read_text()))
                eigen = ".".join(v.get(k, "?") for k in ("WORLD", "MAJOR", "MINOR"))
                break
    lines.append(f"MPS-Basic {commit} ({binary}), CMAKE_BUILD_TYPE={build}, {compiler}, Eigen {eigen}, "
                 "OMP_NUM_THREADS=1")
    try:
        warp_commit = subprocess.run(["git", "-C", str(ROOT), "log", "-1", "--format=%h %cs"], capture_output=True,
                                     text=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True).stdout.strip()
        if dirty:
            diff = subprocess.run(["git", "-C", str(ROOT), "diff", "HEAD"], capture_output=True).stdout
            warp_commit += f" with uncommitted changes (git diff HEAD: sha1 {hashlib.sha1(diff).hexdigest()[:10]})"
    except OSError:
        warp_commit = "?"
    lines.append(f"mps-warp {warp_commit}, warp-lang {wp.config.version}, Python {platform.python_version()}, "
                 f"numpy {np.__version__}, CPU device (Warp's CPU kernels: one thread)")
    cpu = "?"
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    lines.append(f"machine: {platform.node()}, {cpu}, {os.cpu_count()} logical CPUs, {platform.platform()}")
    return lines


def span(values, fmt):
    return f"{fmt.format(min(values))}-{fmt.format(max(values))}" if len(values) > 1 else fmt.format(values[0])


def spread(values) -> float:
    return 100.0 * (max(values) - min(values)) / min(values)


def report(results, cases, lines) -> str:
    out = [f"# mps-warp vs MPS-Basic on the CPU, one thread ({datetime.datetime.now():%Y-%m-%d %H:%M})", ""]
    out += [f"- {line}" for line in lines]
    out += ["", "Times: 'loop' is the stepping with its output (mps-warp: its run's summary, after the solver is made; "
            "MPS-Basic: its process, whose start-up takes milliseconds); 'run CPU' is the CPU time (user + sys, all "
            "threads) of the run (mps-warp: from making the solver to the end, the kernels' load included, Python's "
            "start and imports not; MPS-Basic: the process). CPU/wall is the run's share of one core: below 1, "
            "other processes had the cores part of the time, which lengthens the wall time but hardly the CPU time. "
            "Spread: (max - min) / min.",
            "", "## Runs, in the order run", "",
            "| # | case | code | load before | process wall s | loop s | run CPU s | CPU/wall | steps | ms/step "
            "(loop) | ms/step (CPU) | particle-steps/s (loop) |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for i, r in enumerate(results, 1):
        n = cases[r["case"]]["particles"]
        out.append(f"| {i} | {r['case']} | {r['code']} | {r['load']:.2f} | {r['wall']:.2f} | {r['loop']:.2f} | "
                   f"{r['run_cpu']:.2f} | {r['run_cpu'] / r['run_wall']:.2f} | {r['steps']:,} | "
                   f"{1e3 * r['loop'] / r['steps']:.2f} | {1e3 * r['run_cpu'] / r['steps']:.2f} | "
                   f"{n * r['steps'] / r['loop']:,.0f} |")
    out += ["", "## Min-max per code and case", "",
            "| case | code | particles | steps | ms/step (loop) | spread | particle-steps/s (loop) | ms/step (CPU) "
            "| spread (CPU) | load before |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    medians = {}
    for case in cases:
        for code in ("MPS-Basic", "mps-warp"):
            rs = [r for r in results if r["case"] == case and r["code"] == code]
            if not rs:
                continue
            n = cases[case]["particles"]
            ms = [1e3 * r["loop"] / r["steps"] for r in rs]
            ms_cpu = [1e3 * r["run_cpu"] / r["steps"] for r in rs]
            pss = [n * r["steps"] / r["loop"] for r in rs]
            medians[case, code] = (statistics.median(ms), statistics.median(ms_cpu), spread(ms), spread(ms_cpu))
            out.append(f"| {case} | {code} | {n:,} | {span([r['steps'] for r in rs], '{:,}')} | "
                       f"{span(ms, '{:.2f}')} | {spread(ms):.0f} % | {span(pss, '{:,.0f}')} | "
                       f"{span(ms_cpu, '{:.2f}')} | {spread(ms_cpu):.0f} % | "
                       f"{span([r['load'] for r in rs], '{:.2f}')} |")
    out += [""]
    for case in cases:
        if (case, "MPS-Basic") in medians and (case, "mps-warp") in medians:
            b, w = medians[case, "MPS-Basic"], medians[case, "mps-warp"]
            out.append(f"- {case}: mps-warp's step / MPS-Basic's (medians): {w[0] / b[0]:.2f} in wall time, "
                       f"{w[1] / b[1]:.2f} in CPU time; spread mps-warp {w[2]:.0f} % / MPS-Basic {b[2]:.0f} % (wall), "
                       f"{w[3]:.0f} % / {b[3]:.0f} % (CPU)")
    out += ["", "## The cases", ""]
    for case, c in cases.items():
        courant = [r["courant"] for r in results if r["case"] == case and "courant" in r]
        out.append(f"- {case}: {c['particles']:,} particles ({', '.join(f'{v:,} {k}' for k, v in c['counts'].items())}),"
                   f" l0 = {c['l0']:g} m, end {c['end']:g} s; MPS-Basic's fixed dt = {c['dt']:.6g} s"
                   + (f", its largest Courant number {max(courant):.2f}" if courant else ""))
    out.append("- matched: particles (mps-warp's lattice written as MPS-Basic's input.prof), radii 3.1 l0 for every "
               "operator, 1 wall + 3 dummy layers, gravity, viscosity, collision 0.5 l0 / restitution 0.2, end time, "
               "the step (the dam break: MPS-Basic's fixed dt = end / mps-warp's step count); no VTK from either")
    out.append("- different: pressure solver (MPS-Basic: Eigen BiCGSTAB + diagonal preconditioner to Eigen's default "
               "tolerance, machine epsilon, over all particles' rows; mps-warp: multigrid-preconditioned CG to 1e-6 "
               "over fluid and wall rows), source term (density, relaxation 0.2, compressibility 0.45e-9 / mixed, "
               "gamma 0.01), surface detection (number density 0.97 + particle distribution / asymmetry), gradient "
               "(P_j - P_min / symmetric P_j + P_i), neighbour search (three bucket searches a step / one list "
               "reused while the skin allows)")
    return "\n".join(out) + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--mps-basic", required=True, type=Path, help="MPS-Basic's built binary (build/mps)")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--dambreak-steps", type=int, default=1129,
                   help="MPS-Basic's dam-break steps (fixed dt = end / this): mps-warp's adaptive step count")
    p.add_argument("--cases", default="still water,dam break", help="comma separated: still water, dam break")
    p.add_argument("--set", dest="overrides", action="append", default=[], help="KEY=VALUE for both codes' cases (those MPS-Basic's settings take: spacing, time.end, time.dt, "
                   "the radii, gravity, viscosity, collision) and mps-warp's runs")
    p.add_argument("--work", type=Path, default=None, help="folder for the case folders and logs (default: temp)")
    p.add_argument("--out", type=Path, default=None, help="also write the Markdown report here")
    args = p.parse_args(argv)
    binary = args.mps_basic.resolve()
    if not binary.exists():
        p.error(f"--mps-basic {binary}: no such file")
    work = args.work or Path(tempfile.mkdtemp(prefix="bench_mps_basic_"))
    work.mkdir(parents=True, exist_ok=True)
    chosen = [c.strip() for c in args.cases.split(",") if c.strip()]
    cases = {}
    for name in chosen:
        toml = CASES[name]
        from mps_warp.case import load_case
        end = load_case(str(toml), args.overrides).time.end
        dt = end / args.dambreak_steps if name == "dam break" else None
        cases[name] = write_basic_case(toml, work / name.replace(" ", "_"), dt, args.overrides)
    lines = versions(binary)
    print("\n".join(lines), flush=True)
    print(f"work folder: {work}", flush=True)
    results = []
    for k in range(args.rounds):
        for name in chosen:
            tag = name.replace(" ", "_")
            for code in ("MPS-Basic", "mps-warp"):
                if code == "MPS-Basic":
                    r = run_basic(binary, work / tag, work, f"basic_{tag}_{k}")
                else:
                    r = run_warp(CASES[name], work, f"warp_{tag}_{k}", args.overrides)
                r.update(case=name, code=code, round=k)
                results.append(r)
                n = cases[name]["particles"]
                print(f"round {k + 1} {name:11s} {code:9s} load {r['load']:.2f}  wall {r['wall']:6.2f} s  loop "
                      f"{r['loop']:6.2f} s  run cpu {r['run_cpu']:6.2f} s  {r['steps']:,} steps  "
                      f"{1e3 * r['loop'] / r['steps']:.2f} ms/step  {n * r['steps'] / r['loop']:,.0f} p-steps/s",
                      flush=True)
                if "courant" in r:
                    print(f"  MPS-Basic's largest Courant number: {r['courant']:.2f}", flush=True)
    steps_warp = [r["steps"] for r in results if r["code"] == "mps-warp" and r["case"] == "dam break"]
    if steps_warp and abs(statistics.mean(steps_warp) - args.dambreak_steps) > 0.01 * args.dambreak_steps:
        print(f"note: mps-warp's dam break took {steps_warp} steps, MPS-Basic's {args.dambreak_steps}: pass "
              f"--dambreak-steps {round(statistics.mean(steps_warp))} to match", flush=True)
    after = versions(binary)
    if after != lines:
        lines.append("note: the versions changed during the run (the tree was edited): at the end " + after[1])
    text = report(results, cases, lines)
    print(text)
    if args.out:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
