"""Device parity: the same case for a few steps on the CPU and on CUDA gives the same fields."""

import numpy as np

from mps_warp.case import parse_case
from mps_warp.physics.solver import Solver
from support import SMALL


def run(device, steps=10):
    s = Solver(parse_case(SMALL), device)
    infos = [s.step() for _ in range(steps)]
    return s.state.to_numpy(), infos


def test_cpu_and_cuda_agree(cuda_device):
    cpu, cpu_info = run("cpu")
    gpu, gpu_info = run(cuda_device)
    fluid = cpu["kind"] == 0
    # float32 state: summation order differs between devices (neighbour order in the hash grid), so fields agree
    # to a few float32 ulps per step, amplified a little by the implicit solve.
    np.testing.assert_allclose(gpu["x"], cpu["x"], rtol=0, atol=1e-6)
    vscale = np.abs(cpu["v"][fluid]).max()
    np.testing.assert_allclose(gpu["v"], cpu["v"], rtol=0, atol=1e-3 * vscale)
    pscale = np.abs(cpu["p"]).max()
    np.testing.assert_allclose(gpu["p"], cpu["p"], rtol=0, atol=1e-3 * pscale)
    np.testing.assert_allclose(gpu["n"], cpu["n"], rtol=1e-5)
    assert (gpu["surface"] != cpu["surface"]).sum() <= 2
    for a, b in zip(cpu_info, gpu_info):
        assert abs(a.cg_iterations - b.cg_iterations) <= 3
