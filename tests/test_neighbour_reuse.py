"""The neighbour list kept from step to step (mps_warp/neighbours.py, `mps.reuse_neighbours`): it is built again
only when a particle could have used (most of) half the skin, and until then it still holds every pair within the
kernel radius, at the start of each step and at its end, checked against all pairs by brute force. Inside a step the
list's own check (do the two largest moves since the build add up to the skin?) guards the positions the kernels
read it at; a step that outruns it is taken again with a new list."""

import os

import numpy as np
import warp as wp

from support import CASES
from mps_warp.case import load_case
from mps_warp.physics.solver import Solver

# The dam break at a coarse spacing: a surge front at ~2 m/s moves some particles a fifth of l0 a step.
DAM = ["particles.spacing=0.02", "time.dt=0.001", "output.vtk=false"]


def pairs_within(x: np.ndarray, radius: float) -> set:
    d = np.linalg.norm(x[:, None, :2] - x[None, :, :2], axis=2)
    i, j = np.nonzero((d < radius) & ~np.eye(len(x), dtype=bool))
    return set(zip(i.tolist(), j.tolist()))


def listed_pairs(s: Solver) -> set:
    count = s.nlist.count.numpy()
    nb = s.nlist.neighbours.numpy()
    return {(i, int(nb[m, i])) for i in range(len(count)) for m in range(count[i])}


def test_kept_list_holds_every_pair_within_the_radius(device):
    s = Solver(load_case(os.path.join(CASES, "dam_break.toml"), DAM), device)
    radius = s.nlist.radius - s.nlist.skin  # the largest kernel radius
    steps = 60
    for _ in range(steps):
        before = s.state.x.numpy()
        s.step()
        listed = listed_pairs(s)
        missing_start = pairs_within(before, radius) - listed
        missing_end = pairs_within(s.state.x.numpy(), radius) - listed
        assert not missing_start and not missing_end, (s.step_count, len(missing_start), len(missing_end))
    builds = int(s.nlist.builds.numpy()[0])
    print(f"\ndam break (l0 = 0.02 m) on {device}: the list built {builds} times in {steps} steps")
    assert 1 < builds < steps  # kept, and built again as the front moves


def test_a_list_outrun_inside_a_step_makes_the_step_be_taken_again(device):
    """With the check before each step switched off (the list never counts as stale), the check where the step's
    kernels read the list catches the moves that add up to the skin: the step is taken again with a new list, and
    the list still holds every pair at the start and the end of every step."""
    s = Solver(load_case(os.path.join(CASES, "dam_break.toml"), DAM), device)
    s.nlist.half_skin = 1.0e9  # never stale before a step
    radius = s.nlist.radius - s.nlist.skin
    for _ in range(40):
        before = s.state.x.numpy()
        s.step()
        listed = listed_pairs(s)
        assert not (pairs_within(before, radius) - listed) and not (pairs_within(s.state.x.numpy(), radius) - listed)
    builds = int(s.nlist.builds.numpy()[0])
    print(f"\ndam break on {device}, no check before the steps: {s.retaken_steps} steps taken again, {builds} builds")
    assert s.retaken_steps >= 1 and builds == 1 + s.retaken_steps


def test_list_is_built_again_when_a_particle_moves_far(device):
    s = Solver(load_case(os.path.join(CASES, "hydrostatic.toml"), ["output.vtk=false"]), device)
    for _ in range(3):
        s.step()
    builds = int(s.nlist.builds.numpy()[0])
    assert builds == 1  # still water: the first build holds
    x = s.state.x.numpy()
    fluid = int(np.nonzero(s.state.kind.numpy() == 0)[0][len(x) // 3])
    x[fluid, 0] += 0.46 * s.case.mps.neighbour_skin * s.case.spacing  # past 0.9 of half the skin
    s.state.x.assign(wp.array(x, dtype=wp.vec3, device="cpu"))
    s.nlist.update(s.state.x, s.state.v, (s.upload.device_array, s.clock_slot), s.clock.g)  # the last step's dt
    assert int(s.nlist.builds.numpy()[0]) == builds + 1
    s.nlist.update(s.state.x, s.state.v, (s.upload.device_array, s.clock_slot), s.clock.g)  # the last step's dt
    assert int(s.nlist.builds.numpy()[0]) == builds + 1  # and kept again from there


def test_kept_list_gives_the_same_run_as_one_built_every_step(device):
    """The same neighbours within the radii; only the order they are summed in differs."""
    runs = []
    for reuse in ("true", "false"):
        s = Solver(load_case(os.path.join(CASES, "dam_break.toml"), DAM + [f"mps.reuse_neighbours={reuse}"]), device)
        for _ in range(40):
            s.step()
        runs.append((s.state.x.numpy(), int(s.nlist.builds.numpy()[0])))
    (x_kept, kept), (x_every, every) = runs
    assert every == 40 and kept < every
    difference = np.abs(x_kept - x_every).max() / s.case.spacing
    print(f"\ndam break on {device}: kept list against one built every step after 40 steps: max |dx| = "
          f"{difference:.2e} l0 ({kept} builds against {every})")
    assert difference < 1e-3


def test_outrun_needs_two_moves_that_add_up_to_the_skin(device):
    """A pair the list left out was at least radius apart at the build: it can come within the kernel radius only if
    the two particles' moves add up to the skin. One particle alone moving 0.6 of the skin is not enough; a second
    moving 0.45 of it is."""
    s = Solver(load_case(os.path.join(CASES, "hydrostatic.toml"), ["output.vtk=false"]), device)
    s.step()
    nl, skin = s.nlist, s.case.mps.neighbour_skin * s.case.spacing
    fluid = np.nonzero(s.state.kind.numpy() == 0)[0]
    x = s.state.x.numpy()
    built = nl.built_at.numpy()
    x[:] = built
    x[fluid[10], 0] += 0.6 * skin
    nl.moved.zero_()
    nl.hits.zero_()
    nl.check(wp.array(x, dtype=wp.vec3, device=s.device), 0)
    assert not nl.outrun(nl.hits.numpy())
    x[fluid[200], 1] += 0.45 * skin
    nl.check(wp.array(x, dtype=wp.vec3, device=s.device), 1)
    assert nl.outrun(nl.hits.numpy()) and nl.hits.numpy()[1] == 2


def test_both_list_builds_store_the_same_neighbours_in_the_same_order(device):
    """The CPU's build (every candidate stored, kernels/neighbours.py `branch_free`) and CUDA's (only the neighbours
    stored) give the same counts and the same neighbours in the same order, with room and when a particle has more
    neighbours than the capacity (then the first `capacity` of them, and `most` the true largest count)."""
    from mps_warp.kernels import neighbours as nk
    from mps_warp.physics.neighbours import column_array

    s = Solver(load_case(os.path.join(CASES, "dam_break.toml"), DAM), device)
    for _ in range(20):
        s.step()
    nl, x = s.nlist, s.state.x
    nl._grid(x)
    n = x.shape[0]
    truth = np.bincount([i for i, _ in pairs_within(x.numpy(), nl.radius)], minlength=n)
    for capacity in (5, int(truth.max()) + 3):
        out = []
        for kernel in (nk.build_neighbour_list, nk.build_neighbour_list_branch_free):
            nb = column_array(capacity + 1, n, wp.int32, s.device)
            count = wp.zeros(n, dtype=wp.int32, device=s.device)
            most = wp.zeros(1, dtype=wp.int32, device=s.device)
            wp.launch(kernel, dim=n, device=s.device, inputs=[nl.cells, x, nl.radius], outputs=[nb, count, most])
            out.append((nb.numpy(), count.numpy(), int(most.numpy()[0])))
        (nb_a, count_a, most_a), (nb_b, count_b, most_b) = out
        np.testing.assert_array_equal(count_a, np.minimum(truth, capacity))
        np.testing.assert_array_equal(count_b, count_a)
        assert most_a == most_b == (int(truth.max()) if truth.max() > capacity else 0)
        for i in range(n):
            np.testing.assert_array_equal(nb_b[: count_a[i], i], nb_a[: count_a[i], i])
