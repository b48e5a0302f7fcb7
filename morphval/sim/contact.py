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
    vel = np.zeros(6)
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, body, vel, 0)
    omega, v_origin = vel[:3], vel[3:]
    return v_origin + np.cross(omega, point - data.xipos[body])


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
