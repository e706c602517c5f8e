"""The state API (runtime/state.py): a field declared once by its owner follows the rollback of a failed step, the
checkpoint and the reordering, with no list of fields anywhere else. The test adds a new owner with a per-particle
field that a stage changes at every step and checks all three."""

import os

import numpy as np
import pytest
import warp as wp

from mps_warp.case import load_case
from mps_warp.errors import SimulationError
from mps_warp.io.checkpoint import read_checkpoint, write_checkpoint
from mps_warp.io.output import RunOutput
from mps_warp.physics.solver import Solver
from mps_warp.runtime.state import Field, StateOwner
from support import CASES

CASE = os.path.join(CASES, "rolling_box.toml")  # a wavemaker, a body, gauges: every built-in owner has state
COARSE = ["particles.spacing=0.025", "time.dt=0.002", "output.vtk=false"]


@wp.kernel
def add_to_tag(tag: wp.array(dtype=wp.int32), amount: int):
    i = wp.tid()
    tag[i] = tag[i] + amount


class Tracer(StateOwner):
    """A per-particle tag, different for every particle, that its stage raises by 1000 at every step."""

    def __init__(self, count: int, device):
        self.tag = wp.array(7 * np.arange(count, dtype=np.int32) + 1, dtype=wp.int32, device=device)

    def fields(self):
        return {"tag": Field(self.tag, per_particle=True, rollback=True)}

    def stages(self):
        return [("tracer", lambda dt: wp.launch(add_to_tag, dim=self.tag.shape[0], inputs=[self.tag, 1000],
                                                device=self.tag.device))]


def _solver(device):
    s = Solver(load_case(CASE, COARSE), device)
    tracer = Tracer(s.state.count, s.device)
    s.add_owner("tracer", tracer)
    return s, tracer


def test_a_new_field_follows_the_rollback_of_a_failed_step(device):
    s, tracer = _solver(device)
    for _ in range(2):
        s.step()
    assert "tracer" in s.stage_names
    before, clock = tracer.tag.numpy().copy(), (s.time, s.step_count)
    np.testing.assert_array_equal(before, 7 * np.arange(s.state.count) + 1 + 2000)

    def fail(dt, values):
        raise SimulationError("a failure after the step's device work", step=s.step_count, time=s.time)

    s._finish = fail
    with pytest.raises(SimulationError):
        s.step()
    del s._finish
    assert not np.array_equal(tracer.tag.numpy(), before)  # the failed step's stage ran
    assert s.restore_last_good()
    np.testing.assert_array_equal(tracer.tag.numpy(), before)
    assert (s.time, s.step_count) == clock


def test_a_new_field_follows_the_checkpoint(tmp_path):
    s, tracer = _solver("cpu")
    out = RunOutput(tmp_path, s, "cpu")
    for _ in range(3):
        out.record_step(s.step())
    write_checkpoint(tmp_path, s, out, next_frame=1.0)
    out.close("running")
    case, _, state = read_checkpoint(tmp_path)
    assert set(state) == set(s.owners)
    np.testing.assert_array_equal(state["tracer"]["tag"], tracer.tag.numpy())
    second, second_tracer = _solver("cpu")
    second.load_state_dict(state)
    np.testing.assert_array_equal(second_tracer.tag.numpy(), tracer.tag.numpy())
    assert second.time == s.time and second.step_count == 3
    a, b = s.step(), second.step()  # and the restarted solver goes on as the first does, bit for bit
    assert (a.cg_iterations, a.cg_residual, a.bodies, a.gauges) == (b.cg_iterations, b.cg_residual, b.bodies, b.gauges)
    np.testing.assert_array_equal(second_tracer.tag.numpy(), tracer.tag.numpy())


def test_a_new_field_follows_the_reordering(device):
    s, tracer = _solver(device)
    s.step()
    tag = s.initial_order(tracer.tag.numpy())
    rng = np.random.default_rng(5)
    s.apply_permutation(wp.array(rng.permutation(s.state.count).astype(np.int32), dtype=wp.int32, device=s.device))
    s.reorder()
    ids = s.state.id.numpy()
    assert not np.array_equal(ids, np.arange(s.state.count))
    np.testing.assert_array_equal(tracer.tag.numpy(), tag[ids])


def test_a_field_of_the_wrong_shape_is_refused():
    from mps_warp import CaseError

    s, tracer = _solver("cpu")
    state = s.state_dict()
    state["tracer"]["tag"] = state["tracer"]["tag"][:-1]
    with pytest.raises(CaseError, match="tracer.*tag has shape"):
        s.load_state_dict(state)
