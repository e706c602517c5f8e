"""Golden states: every shipped CPU case (and the paper-scale cases at a coarse spacing) for a few steps against
the state stored in tests/golden/ when the numerics were last changed on purpose. On the CPU the run must give it
bit for bit (a restructuring changes nothing); on CUDA within round-off (its threads sum in another order and
its compiler fuses other multiply-adds, so sums round differently)."""

import os

import numpy as np
import pytest

from support import FIELDS, GOLDEN, GOLDEN_CASES, golden_run, golden_spacing

DIAGNOSTICS = ("time", "dt", "cg_iterations", "cg_residual", "max_velocity", "surface_count", "paddle", "gauges",
               "bodies")
# Computed on the host in float64 by numpy and scipy (the paddle's formula, its wavenumber by brentq), not by the
# kernels: a newer numpy may change their last bit (numpy 2.4.6 against the golden files' did, by 1 ulp, while every
# particle field stayed bit for bit: the kernels take the paddle in float32).
HOST_FLOAT64 = ("paddle",)


def _golden(name: str) -> dict:
    path = os.path.join(GOLDEN, f"{name}_cpu.npz")
    with np.load(path) as data:
        return dict(data)


@pytest.mark.parametrize("name", list(GOLDEN_CASES))
def test_cpu_run_is_the_golden_state_bit_for_bit(name):
    path, overrides, steps = GOLDEN_CASES[name]
    ours = golden_run(path, overrides, steps, "cpu")
    gold = _golden(name)
    for key in FIELDS + DIAGNOSTICS:
        if key in HOST_FLOAT64:
            np.testing.assert_allclose(ours[key], gold[key], rtol=1e-12, atol=1e-15, err_msg=f"{name}: {key}")
        else:
            np.testing.assert_array_equal(ours[key], gold[key], err_msg=f"{name}: {key}")


@pytest.mark.cuda
@pytest.mark.parametrize("name", list(GOLDEN_CASES))
def test_cuda_run_is_the_golden_state_within_round_off(cuda_device, name):
    path, overrides, steps = GOLDEN_CASES[name]
    ours = golden_run(path, overrides, steps, cuda_device)
    gold = _golden(name)
    np.testing.assert_array_equal(ours["time"], gold["time"])
    # Measured on an H200 (bench/golden_diff.py, bench/NOTES.md): positions within 2.4e-5 l0, speeds 1.9e-4 of the
    # largest, pressures 4.3e-5, the same surface flags and CG iterations, body series within 3.2e-3 of their scale.
    assert np.abs(ours["x"] - gold["x"]).max() <= 1e-3 * golden_spacing(path, overrides), name
    speed = max(float(np.abs(gold["v"]).max()), 1e-6)
    assert np.abs(ours["v"] - gold["v"]).max() <= 1e-2 * speed, name
    pressure = max(float(np.abs(gold["p"]).max()), 1.0)
    assert np.abs(ours["p"] - gold["p"]).max() <= 1e-2 * pressure, name
    assert np.mean(ours["surface"] != gold["surface"]) <= 0.01, name
    assert np.abs(ours["cg_iterations"] - gold["cg_iterations"]).max() <= 2, name
    for key in ("gauges", "bodies"):
        scale = max(float(np.nanmax(np.abs(gold[key]))) if gold[key].size else 0.0, 1e-9)
        np.testing.assert_allclose(ours[key], gold[key], atol=1e-2 * scale, rtol=0, err_msg=f"{name}: {key}")
