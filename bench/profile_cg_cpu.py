"""The conjugate-gradient solve of a CPU step, taken apart: each piece of an iteration captured in a CPU graph of its
own and replayed, at a state reached by running the case (the dam break mid-run by default).

    python bench/profile_cg_cpu.py [--case cases/dam_break.toml] [--steps 560] [--repeats 300]

Pieces: the matrix-vector product (pk.matvec), one dot product (Dot, its tiled passes), the preconditioner
(multigrid V-cycle, `apply`; or nothing for Jacobi), the vector updates, and one whole iteration
(ConjugateGradient._iterate) and one whole solve from the step's right-hand side (the warm start as the step has it).
Times are thread CPU per replay (the median of 5 batches), so other processes on the machine count little.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import warp as wp

from mps_warp.case import load_case
from mps_warp.kernels import linalg as lk
from mps_warp.physics.solver import Solver

ROOT = Path(__file__).resolve().parents[1]


def replay_cost(device, fn, repeats: int) -> float:
    """Microseconds of thread CPU per replay of fn captured in a CPU graph (median of 5 batches)."""
    fn()  # plain once: kernels loaded, recorded launches made
    with wp.ScopedCapture(device=device) as cap:
        fn()
    wp.capture_launch(cap.graph)
    out = []
    for _ in range(5):
        c0 = time.thread_time()
        for _ in range(repeats):
            wp.capture_launch(cap.graph)
        out.append((time.thread_time() - c0) / repeats * 1e6)
    return statistics.median(out)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--case", default=str(ROOT / "cases" / "dam_break.toml"))
    p.add_argument("--set", dest="overrides", action="append", default=[])
    p.add_argument("--steps", type=int, default=560, help="steps run before the pieces are timed")
    p.add_argument("--repeats", type=int, default=300)
    args = p.parse_args(argv)
    device = wp.get_device("cpu")
    case = load_case(args.case, args.overrides + ["output.vtk=false"])
    s = Solver(case, device)
    its = []
    for _ in range(args.steps):
        its.append(s.step().cg_iterations)
    pr = s.pressure
    cg, mg = pr.cg, pr.multigrid
    n = cg.r.shape[0]
    unknowns = int(pr.row_count.numpy().astype(bool).sum()) if hasattr(pr, "row_count") else n
    nnz = float(pr.row_count.numpy().sum()) if hasattr(pr, "row_count") else float("nan")
    one, zero = cg._one, cg._zero
    pieces = {
        "matvec (A p)": lambda: pr.matvec(cg.p, cg.ap, cg.ap, one, zero),
        "one dot product": lambda: cg.dot(cg.p, cg.ap, cg.dots, lk.PAP),
        "dot pair (r.z, r.r)": lambda: cg.dot(cg.r, cg.z, cg.dots, lk.RZ_NEW, c=cg.r),
        "update_direction (p = z + beta p)": lambda: cg._launch(lk.update_direction, [cg.dots, cg.z, cg.p]),
        "advance (the loop's flags, 1 thread)": lambda: cg._launch(lk.advance, [cg.dots, cg.flags, cg._tol2,
                                                                                cg.max_iterations], dim=1),
    }
    if mg is not None:
        pieces["preconditioner (V-cycle, apply)"] = lambda: mg.apply(cg.r, cg.z)
        mg.apply(cg.r, cg.z)  # records the cycle's launches: each is timed on its own below
        for k, cmd in enumerate(mg._commands):
            pieces[f"  V-cycle launch {k}: {cmd.kernel.key} ({cmd.bounds.size:,} threads)"] = cmd.launch
    # one iteration as the solve runs it (the loop's body), on copies of the loop state put back after
    saved = [wp.clone(a) for a in (cg.r, cg.z, cg.p, cg.ap, pr.x, cg.dots, cg.flags)]

    def restore():
        for a, b in zip((cg.r, cg.z, cg.p, cg.ap, pr.x, cg.dots, cg.flags), saved):
            wp.copy(a, b)

    cg._operator, cg._b, cg._x, cg._m = pr, pr.b, pr.x, mg
    pieces["one CG iteration (_iterate)"] = lambda: (restore(), cg._iterate())
    pieces["restore (7 copies, subtracted above)"] = restore
    pieces["whole solve (step's rhs, warm start)"] = lambda: (restore(), pr.solve(s.state))
    print(f"{case.case.name} after {args.steps} steps (t = {s.time:.4f} s): {s.particles.count:,} particles, "
          f"{n:,} CG rows ({unknowns:,} with entries), {nnz / max(unknowns, 1):.1f} entries a row; "
          f"CG iterations a step so far: mean {statistics.mean(its):.1f}, last {its[-1]}; warp-lang "
          f"{wp.config.version}; preconditioner {case.ppe.preconditioner}"
          + (f" ({mg.describe()})" if mg is not None and hasattr(mg, "describe") else ""))
    costs = {}
    for name, fn in pieces.items():
        costs[name] = replay_cost(device, fn, args.repeats)
    r = costs.pop("restore (7 copies, subtracted above)")
    costs["one CG iteration (_iterate)"] -= r
    costs["whole solve (step's rhs, warm start)"] -= r
    restore()
    print("\n| piece | us (thread CPU, replayed from a CPU graph) |\n|---|---|")
    for name, c in costs.items():
        print(f"| {name} | {c:.1f} |")
    print(f"| (the restore copies, subtracted) | {r:.1f} |")


if __name__ == "__main__":
    main()
