"""Dam break (cases/dam_break.toml as shipped, a / 20): the surge front against Martin & Moyce (1952)."""

import os

import numpy as np

from support import CASES
from mps_warp.analysis.validation import compare_front, dam_break_front
from mps_warp.case import load_case
from mps_warp.physics.solver import Solver


def test_surge_front_against_martin_moyce(device):
    case = load_case(os.path.join(CASES, "dam_break.toml"))
    front = dam_break_front(Solver(case, device), T_end=2.6)
    c = compare_front(front, T_max=2.5)
    worst = np.abs(c["relative_error"]).max()
    print(f"\ndam break on {device}: front error vs Martin & Moyce (T <= 2.5) up to {100 * worst:.1f} %, "
          f"front speed {c['speed_sim']:.3f} vs {c['speed_mm']:.3f}, best time shift {c['time_shift']:+.2f}, "
          f"error after the shift up to {100 * np.abs(c['aligned_error']).max():.1f} %")
    assert front[0, 1] < 1.05  # the column starts at Z = 1
    # The front speed over T in [1.4, 2.5] is the robust observable: within 10 %.
    assert abs(c["speed_sim"] / c["speed_mm"] - 1) < 0.10
    # The experiment lags by the gate's opening time: the simulated front leads by a time shift between 0 and
    # 0.4 (measured +0.22 at a/20, the same at a/40: docs/validation.md); aligned, within 10 % everywhere
    # (8 % measured, at the earliest times where the gate matters most).
    assert 0.0 <= c["time_shift"] <= 0.4
    assert np.abs(c["aligned_error"]).max() < 0.10
    # Unaligned, the front is never more than 20 % ahead nor behind the measured one.
    assert worst < 0.20
