"""The one judgement of "stabilized", used by the scenarios, the studies and the report.

A closed-loop run is *stabilized* when it did not diverge, ran its full
duration, and every coordinate stayed within ``SETTLE_BAND`` of the goal over
the last ``SETTLE_WINDOW`` of the run. The coordinates it is judged in are the
caller's to choose and to state: the scenarios judge the thesis's dimensional
coordinates (rad, or m for a cart), so that a full and a dimensionless run of
one system are judged alike; the growth studies judge the target's
dimensionless ones, so that a 10 km arm is held to the same standard as its
cart (its arm angle alone would be within any band).
"""
from __future__ import annotations

import numpy as np

#: |q - q_goal| below this counts as settled. The thesis's figures end with errors
#: of ~1e-3; 0.02 is the usual 2 % band on initial errors of ~1.
SETTLE_BAND = 0.02
#: the band must hold over this last fraction of the run
SETTLE_WINDOW = 0.2


def error_to_goal(q, goal) -> np.ndarray:
    """max over coordinates of |q - goal|, per sample."""
    return np.max(np.abs(np.asarray(q) - np.asarray(goal, float)), axis=1)


def stabilized(t, q, goal, *, diverged: bool) -> bool:
    """The judgement of the module docstring for samples (t, q); ``diverged`` also for
    a run that stopped before its duration."""
    if diverged or len(t) == 0:
        return False
    err = error_to_goal(q, goal)
    window = t >= t[-1] - SETTLE_WINDOW * (t[-1] - t[0])
    return bool(np.all(err[window] <= SETTLE_BAND))


def settling_time(t, q, goal) -> float:
    """The first time after which the error stays within the band (of a stabilized run)."""
    outside = np.flatnonzero(error_to_goal(q, goal) > SETTLE_BAND)
    return float(t[outside[-1] + 1]) if len(outside) else 0.0
