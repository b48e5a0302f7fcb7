"""The one judgement of "stabilized", used by the scenarios, the studies and the report.

A closed-loop run is *stabilized* when it did not diverge, ran its full
duration, and every coordinate stayed within ``SETTLE_BAND`` of the goal over
the last ``SETTLE_WINDOW`` of the run. The coordinates it is judged in are the
caller's to choose and to state: the scenarios judge the thesis's dimensional
coordinates (rad, or m for a cart), so that a full and a dimensionless run of
one system are judged alike; the growth studies judge the target's
dimensionless ones, so that a 10 km arm is held to the same standard as its
cart (its arm angle alone would be within any band). ``stabilized`` judges one run's
samples; ``settled`` the same on errors already taken, one run's or a batch's
(``sim.batch`` keeps each run's error over the window, and the basins judge it here).
"""
from __future__ import annotations

import numpy as np

#: |q - q_goal| below this counts as settled. The thesis's figures end with errors
#: of ~1e-3; 0.02 is the usual 2 % band on initial errors of ~1.
SETTLE_BAND = 0.02
#: the band must hold over this last fraction of the run
SETTLE_WINDOW = 0.2


def error_to_goal(q, goal) -> np.ndarray:
    """max over coordinates of |q - goal|, per sample (and per run: q (samples, [runs,] n))."""
    return np.max(np.abs(np.asarray(q) - np.asarray(goal, float)), axis=-1)


def window(t) -> np.ndarray:
    """Which samples of the times ``t`` lie in the judged window: the last
    ``SETTLE_WINDOW`` of the run, t >= t_end - SETTLE_WINDOW (t_end - t_0)."""
    t = np.asarray(t, float)
    return t >= t[-1] - SETTLE_WINDOW * (t[-1] - t[0])


def settled(t, errors, *, diverged):
    """The judgement on errors to the goal: ``errors`` (k,) for one run or (k, runs) for a
    batch, the error at each of the last k samples of ``t``, k covering the ``window``;
    ``diverged`` (a bool or one per run) for a run that failed or stopped early. A bool,
    or a boolean array per run."""
    t, errors = np.asarray(t, float), np.asarray(errors, float)
    failed = np.asarray(diverged, bool)
    if len(t) == 0 or failed.all():   # a batch whose every run failed may stop early
        return np.zeros(failed.shape, bool) if failed.ndim else False
    inside = window(t)
    skipped = len(t) - len(errors)
    if skipped < 0 or inside[:skipped].any():
        raise ValueError(f"errors of the last {len(errors)} of {len(t)} samples do not cover "
                         f"the window ({np.count_nonzero(inside)} samples)")
    within = np.all(errors[inside[skipped:]] <= SETTLE_BAND, axis=0) & ~failed
    return within if within.ndim else bool(within)


def stabilized(t, q, goal, *, diverged: bool) -> bool:
    """The judgement of the module docstring for samples (t, q); ``diverged`` also for
    a run that stopped before its duration."""
    if diverged or len(t) == 0:
        return False
    return settled(t, error_to_goal(q, goal), diverged=False)


def settling_time(t, q, goal) -> float:
    """The first time after which the error stays within the band (of a stabilized run)."""
    outside = np.flatnonzero(error_to_goal(q, goal) > SETTLE_BAND)
    return float(t[outside[-1] + 1]) if len(outside) else 0.0
