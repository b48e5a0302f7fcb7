"""Rolling by frictional contact: the slip of the contact variant's ball.

The ``contact`` variant of ``ball_beam`` and ``ball_arc`` writes no rolling
constraint; whether the ball rolls is measured. The slip velocity is the
tangential velocity of the ball's material point at the contact relative to
the surface's material point there (both from ``mj_objectVelocity``); rolling
without slip is slip = 0.
"""
from __future__ import annotations

import mujoco
import numpy as np


def _point_velocity(model, data, body: int, point) -> np.ndarray:
    """v_origin + omega x r of ``body``'s material point at ``point``, r from its centre of
    mass; the cross product written out on floats (``numpy.cross``'s arithmetic, term for
    term, without its ~10 us of overhead: this runs at every step of a contact run)."""
    vel = np.zeros(6)
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, body, vel, 0)
    (w0, w1, w2), v_origin = vel[:3].tolist(), vel[3:]
    r0, r1, r2 = (point - data.xipos[body]).tolist()
    return v_origin + np.array((w1 * r2 - w2 * r1, w2 * r0 - w0 * r2, w0 * r1 - w1 * r0))


def slip_speed(model, data) -> float:
    """|tangential relative velocity| at the ball's contact (0 with no contact)."""
    ball = model.geom("ball").id
    worst = 0.0
    for i in range(data.ncon):
        c = data.contact[i]
        if ball not in (c.geom1, c.geom2):
            continue
        b1, b2 = model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2]
        rel = _point_velocity(model, data, b1, c.pos) - _point_velocity(model, data, b2, c.pos)
        normal = c.frame[:3]
        worst = max(worst, float(np.linalg.norm(rel - rel.dot(normal) * normal)))
    return worst
