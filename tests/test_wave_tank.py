"""A short coarse wave flume (cases/wave_tank_short.toml: h = 0.3 m, T = 0.8 s, H = 0.03 m, l0 = 0.02 m, 5.2 s): the
wave at the 0.8 m gauge has the paddle's period and a first harmonic within the band the resolution study allows,
the beach keeps the water, and CUDA gives the same wave as the CPU. Two schemes: the case as shipped (the difference
gradient with the corrective matrix, shifting, collisions from 0.8 l0, dt = 1.4 ms; the scheme of every shipped
wave case since 2026-12-16) and the paper's eq. (5) (the schema's defaults, dt = 0.9 ms). Eq. (5)'s runs only where
a GPU is present (its CPU run is the reference of its CUDA half; on the CPU-only CI machine it would cost 160 s of
the 10-minute suite).

Why the shipped scheme's band (CPU, bench/flume_check.py, 2026-12-16): four runs at dt = 1.4 ms whose only
difference is round-off-sized (ppe.tolerance 5e-7, 7e-7, 1e-6, 2e-6) gave H1 / H = 0.955-1.010, spectral T
0.792-0.800 s, phase lags -9.5 to -14.6 deg, the deepest particle behind the beach 0.02-0.49 l0, the interior n
+0.52 to +0.58 % over the first step's, column packing +1.04 to +1.14 %. At dt = 0.9 ms: 0.996; at l0 = 0.01 m:
0.966 (2026-12-15). So 0.85 < H1 / H < 1.12: about 0.1 outside the spread on either side. Its CUDA half has not yet
run on a GPU (bench/NOTES.md); it uses eq. (5)'s CPU-vs-CUDA bounds below.

Eq. (5), why its tolerances (docs/wave_tank.md, CPU, 0.8 m gauge, window 2.75-5.2 s). The measures are the least-squares
first harmonic at the paddle's frequency (H1 = 2 |A|) and the spectral period (the largest harmonic over
0.5-2 f). Zero-crossing heights are not used: at 1.5 spacings of wave height, particle noise adds false crossings.
- With one radius of 3.1 l0 (the default since 2026-12-14): H1 / H = 0.772 at l0 = 0.02 m and 0.813 at 0.01 m
  (the resolution study); four runs at 0.02 m whose only difference is round-off-sized (ppe.tolerance 5e-7 to
  1.25e-6) gave 0.749-0.824, spectral T 0.788-0.796 s; four more (5e-7, 7e-7, 1.25e-6, 2e-6, 2026-12-14) gave H1 / H
  0.717-0.784, spectral T 0.784-0.792 s and first-harmonic phase lags of -34.7 to -48.5 deg.
- CUDA against the CPU in one pytest session on an H100 (2026-12-14): H1 22.48 against 23.16 mm (-2.9 %), spectral
  T 0.7805 against 0.7960 s (-1.9 %, 0.5 % under the lowest CPU run's: the 2 % bound below has little margin; the
  spectral period moves in steps of 0.4 % and a 3-wave window resolves it poorly, hence the phase check), phase lag
  -41.4 against -36.1 deg.
- With the former radii (2.1 / 4.0 l0) the height was chaotic: two builds differing only in round-off gave
  H1 -36.0 % and -56.9 %; hence the former band of 0.30-1.10.
So the test asserts:
- the spectral period within 3 %;
- eq. (5): 0.60 < H1 / H < 1.05: 0.12 under the lowest of the round-off spread;
- CPU against CUDA: period within 2 %, H1 within 15 % (about twice the round-off spread of 0.75-0.82), phase lag
  within 20 deg (about one and a half times the round-off spread of 14 deg).
- The water's volume by column packing over the flat bottom (mps_warp.analysis.column_packing, which does not use n)
  at most 4.5 % over the lattice's: eq. (5) +3.1 % at l0 = 0.02 m (the top row settles half a spacing; +1.3 % at
  0.01 m), with re_gradient 5.0 +3.2 %, with the surface detected at re_density 5.0 l0 +6.3 to +7.4 % (CPU,
  bench/flume_check.py, 2026-12-15); the interior n within 1 % as well."""

import os

import warnings

import numpy as np
import pytest

from support import CASES, DEVICES
from mps_warp.analysis.validation import column_packing
from mps_warp.case import load_case
from mps_warp.scene.particles import FLUID, beach_polygon
from mps_warp.scene.polygons import inside_polygon
from mps_warp.analysis.report import analyse_gauge, steady_window
from mps_warp.physics.solver import Solver
from mps_warp.physics.wavemaker import regular_wave

PERIOD_TOLERANCE = 0.03
PACKING_BOUND = 0.045  # the flat bottom's column packing over the lattice's (see above)
FLAT_BOTTOM = (0.3, 2.0)  # m: between the paddle's near field and the beach's toe
# The case as shipped (the difference scheme), and the paper's eq. (5) as the schema's defaults give it, at the dt it
# was measured at.
SCHEMES = {"difference": [],
           "eq5": ["mps.gradient=symmetric", "mps.gradient_correction=none", "shifting.enabled=false",
                   "collision.distance=0.5", "time.dt=0.0009"]}
HEIGHT_RANGE = {"difference": (0.85, 1.12), "eq5": (0.60, 1.05)}
WAVES = {}


@pytest.mark.slow
@pytest.mark.parametrize("scheme", list(SCHEMES))
def test_short_flume_wave_period_height_and_volume(device, scheme):
    if scheme == "eq5" and len(DEVICES) == 1:
        pytest.skip("eq. (5)'s flume (160 s of CPU) runs as the CPU reference of its CUDA comparison, so only where a "
                    "GPU is present; the CI's CPU-only suite tests the shipped scheme's flume")
    case = load_case(os.path.join(CASES, "wave_tank_short.toml"), ["output.vtk=false"] + SCHEMES[scheme])
    s = Solver(case, device)
    count = int((s.particles.kind == FLUID).sum())
    t, eta, n_start = [], [], None
    while s.time < case.time.end - 1e-9:
        info = s.step()
        if n_start is None:
            fluid = s.state.kind.numpy() == FLUID
            n_start = s.state.n.numpy()[fluid], s.state.surface.numpy()[fluid] == 1
        t.append(info.time)
        eta.append(info.gauges[0])
    t, eta = np.array(t), np.array(eta, dtype=float)
    wave = regular_wave(case)
    x = case.gauge[0].x
    r = analyse_gauge(t, eta, x, wave, steady_window(case, wave, x, t[-1]), case.gauge[0].name)
    print(f"\nshort flume ({scheme}) on {device}: {r.text()}")
    assert r.spectral_period == pytest.approx(wave.period, rel=PERIOD_TOLERANCE)
    low, high = HEIGHT_RANGE[scheme]
    assert low < r.harmonic_height / wave.height < high
    # The beach keeps the water: no fluid particle inside the slope or lost, and the interior number density (the
    # water's volume per particle) within 1 % of the first step's.
    fluid = s.state.kind.numpy() == FLUID  # the memory order changes every particles.reorder_every steps
    xs = s.state.x.numpy()[fluid]
    assert len(xs) == count and np.isfinite(xs).all()
    # Inside the slope's polygon means behind its ideal surface; the beach's wall particles sit on the lattice
    # sites 0.09-1.21 l0 behind that line (a staircase), and the swash runs into the staircase's pockets (0.87 l0
    # measured with one radius). Through the wall layer means deeper than 1.5 l0.
    behind = inside_polygon(xs[:, 0], xs[:, 1], beach_polygon(case))
    slope = case.beach.slope
    depth = (slope * (xs[:, 0] - case.beach.toe) - xs[:, 1]) / np.hypot(1.0, slope)
    assert not (behind & (depth > 1.5 * case.spacing)).any()
    assert (xs[:, 1] > 0).all() and (xs[:, 0] < case.tank.width).all()
    n_end, surface_end = s.state.n.numpy()[fluid], s.state.surface.numpy()[fluid] == 1
    (n0, surface0) = n_start
    assert n_end[~surface_end].mean() / n0[~surface0].mean() == pytest.approx(1.0, abs=0.01)
    packing, _ = column_packing(xs, case.spacing, FLAT_BOTTOM)
    print(f"short flume ({scheme}) on {device}: column packing {100 * (packing - 1):+.2f} % over the lattice's")
    assert 1.0 - PACKING_BOUND < packing < 1.0 + PACKING_BOUND
    WAVES[scheme, device] = r
    cpu = WAVES.get((scheme, "cpu"))
    if device != "cpu" and cpu is None:
        warnings.warn(f"the CPU run of this test ({scheme}) was not selected: CPU-vs-{device} comparison NOT made")
    if device != "cpu" and cpu is not None:  # gpu_session.sh selects the CPU case too, which runs first
        assert r.spectral_period == pytest.approx(cpu.spectral_period, rel=0.02)
        assert r.harmonic_height == pytest.approx(cpu.harmonic_height, rel=0.15)
        assert abs((r.phase_lag - cpu.phase_lag + 180.0) % 360.0 - 180.0) < 20.0
