"""The step is assembled from the case: a scene launches no kernel it does not need."""

import warp as wp

from mps_warp.case import parse_case
from mps_warp.kernels import integration as ik
from mps_warp.kernels import operators as ok
from mps_warp.kernels import shifting as shk
from mps_warp.physics.solver import Solver
from support import SMALL


def launched_kernels(monkeypatch, case_text, steps=2):
    names = []
    real = wp.launch

    def spy(kernel, *args, **kwargs):
        names.append(kernel.key)
        return real(kernel, *args, **kwargs)

    monkeypatch.setattr(wp, "launch", spy)
    s = Solver(parse_case(case_text), "cpu")
    for _ in range(steps):
        s.step()
    return s, set(names)


def test_full_scene_runs_every_stage(monkeypatch):
    s, names = launched_kernels(monkeypatch, SMALL)
    assert s.stage_names == ["neighbours", "viscosity", "predictor", "collision", "density", "surface", "divergence",
                             "pressure_assembly", "pressure_solve", "corrector", "health"]
    for k in (ok.viscous_acceleration, ok.velocity_divergence, ik.collision_impulse, ik.apply_collision):
        assert k.key in names
    assert shk.shifting_displacement.key not in names  # off unless the case asks


def test_shifting_runs_after_the_corrector_when_asked(monkeypatch):
    s, names = launched_kernels(monkeypatch, SMALL + "\n[shifting]\nenabled = true\n")
    assert s.stage_names[s.stage_names.index("corrector") + 1] == "shifting"
    assert shk.shifting_displacement.key in names and shk.apply_shift.key in names


def test_inviscid_scene_without_collision_launches_no_such_kernel(monkeypatch):
    text = SMALL + "\n[physics]\nviscosity = 0.0\n[collision]\nenabled = false\n[ppe]\nsource = 'density'\n"
    s, names = launched_kernels(monkeypatch, text)
    assert "viscosity" not in s.stage_names and "collision" not in s.stage_names
    assert "divergence" not in s.stage_names
    for k in (ok.viscous_acceleration, ok.velocity_divergence, ik.collision_impulse, ik.apply_collision):
        assert k.key not in names
    assert ik.predict.key in names and ok.pressure_gradient.key in names
