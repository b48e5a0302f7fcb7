"""Ball and free joints: the equations in MuJoCo's velocity coordinates, by Kane's method.

A ``Ball`` or ``Free`` joint's qpos holds a unit quaternion and its qvel an angular
velocity (``description``), so there are more positions than velocities and
Lagrange's equation in q, q' (``derive``) does not apply. Kane's method does
(Kane & Levinson, *Dynamics: Theory and Applications*, 1985, chapter 6): with the
generalized speeds u chosen as MuJoCo's qvel, the kinematic differential equations
are q' = u for a hinge or slide, the quaternion's

    q_w' = -(q_x w_x + q_y w_y + q_z w_z)/2,   q_x' = (q_w w_x + q_y w_z - q_z w_y)/2,
    q_y' = (q_w w_y - q_x w_z + q_z w_x)/2,    q_z' = (q_w w_z + q_x w_y - q_y w_x)/2

for w in the body's own frame (q' = q (x) (0, w) / 2), and p' = v for a free joint's
position in the world; ``sympy.physics.mechanics.KanesMethod`` forms M(q) u' = f(q, u)
from the bodies' frames and points (placed as ``spatial`` places them; a ball's body
turned by the quaternion's rotation matrix about its anchor, a free body at p turned
from the world) and gravity. The bias is -f, plus each joint's damping d u and spring
k (q - q_ref) (hinges and slides), and the armatures join M's diagonal, as MuJoCo's
``qfrc_bias - qfrc_passive`` and ``qM`` hold them.

``crosscheck`` holds M and the bias against MuJoCo's, on the description's own MJCF at
random states (quaternions uniform on the sphere), and the numeric tree against MuJoCo
on that model (``numeric.check``). Nothing else takes a description with these joints
(``derive.refuse_quaternions``).
"""
from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np

from ..checks.crosscheck import MUJOCO_TOLERANCE, relative_errors, worst
from .description import WORLD, Ball, Free, Hinge, Link, Mechanism, Slide
from .spatial import _centre, _sign, axis_in_body, body_zero, inertia_dyadic, quaternion_matrix


class Equations(NamedTuple):
    """M(q) and the bias b(q, u) (M u' + b = B u) in the symbols q (MuJoCo's qpos order)
    and u (qvel order), in the parameter symbols."""

    q: list
    u: list
    M: object
    bias: object


def quaternion_rates(quat, w) -> list:
    """q' = q (x) (0, w) / 2 for w in the body's frame (module docstring)."""
    qw, qx, qy, qz = quat
    wx, wy, wz = w
    return [-(qx * wx + qy * wy + qz * wz) / 2, (qw * wx + qy * wz - qz * wy) / 2,
            (qw * wy - qx * wz + qz * wx) / 2, (qw * wz + qx * wy - qy * wx) / 2]


def _names(j) -> tuple:
    """(qpos names, qvel names) of a joint."""
    if isinstance(j, (Ball, Free)):
        return j.positions, j.velocities
    return (j.coordinate,), (f"{j.coordinate}_d",)


def _place(mech: Mechanism, out: dict, k: int, j, q, u) -> None:
    """Place ``j``'s child (``spatial.frames`` for hinges and slides; module docstring)."""
    import sympy.physics.mechanics as me

    world, origin = out[WORLD]
    zero = body_zero(mech, j.child)
    if isinstance(j, Free):
        frame = me.ReferenceFrame(f"B{k}")
        frame.orient_explicit(world, quaternion_matrix(q[3:]))
        frame.set_ang_vel(world, u[3] * frame.x + u[4] * frame.y + u[5] * frame.z)
        out[j.child] = (frame, origin.locatenew(f"P{k}", q[0] * world.x + q[1] * world.y
                                                + q[2] * world.z))
        return
    if mech.parent_joint(j.child) is j:
        frame, point = out[j.parent]
        along, across = (mech.expression(v) for v in mech.attach(j))
        point = point.locatenew(f"P{k}", along * frame.x + across * frame.z)
        if zero != 0:
            frame = frame.orientnew(f"Z{k}", "Axis", (zero, -frame.y))
    else:
        frame, point = out[j.child]
    if isinstance(j, Ball):
        turned = me.ReferenceFrame(f"B{k}")
        turned.orient_explicit(frame, quaternion_matrix(q))
        turned.set_ang_vel(frame, u[0] * turned.x + u[1] * turned.y + u[2] * turned.z)
        out[j.child] = (turned, point)
        return
    b = axis_in_body(mech, j, zero)
    axis = b[0] * frame.x + b[1] * frame.y + b[2] * frame.z
    if isinstance(j, Hinge):
        turned = me.ReferenceFrame(f"B{k}")
        turned.orient_axis(frame, axis, _sign(j.sense) * q[0])
        frame = turned
    else:
        point = point.locatenew(f"S{k}", q[0] * axis)
    out[j.child] = (frame, point)


@functools.lru_cache(maxsize=None)
def equations(mech: Mechanism) -> Equations:
    """M and the bias of ``mech`` by Kane's method (module docstring)."""
    import sympy as sp
    import sympy.physics.mechanics as me

    t = me.dynamicsymbols._t
    qs, us, kd = [], [], []
    out = {WORLD: (me.ReferenceFrame("N"), me.Point("O"))}
    out[WORLD][1].set_vel(out[WORLD][0], 0)
    for k, j in enumerate(mech.joints):
        pos, vel = _names(j)
        q = [sp.Function(n, real=True)(t) for n in pos]
        u = [sp.Function(n, real=True)(t) for n in vel]
        if isinstance(j, Ball):
            rates = quaternion_rates(q, u)
        elif isinstance(j, Free):
            rates = list(u[:3]) + quaternion_rates(q[3:], u[3:])
        else:
            rates = list(u)
        kd += [x.diff(t) - r for x, r in zip(q, rates)]
        _place(mech, out, k, j, q, u)
        qs, us = qs + q, us + u
    world, origin = out[WORLD]
    g = mech.expression(mech.gravity)
    bodies, loads = [], []
    for body in mech.bodies:
        frame, point = out[body.name]
        c = _centre(mech, body, frame, point)
        c.set_vel(world, c.pos_from(origin).dt(world))  # from the world's origin, said once
        m = mech.expression(body.mass)
        if isinstance(body, Link):
            inertia = (inertia_dyadic(mech, body, frame), c)
            bodies.append(me.RigidBody(body.name, c, frame, m, inertia))
        else:
            bodies.append(me.Particle(body.name, c, m))
        loads.append((c, -m * g * world.z))
    km = me.KanesMethod(world, q_ind=qs, u_ind=us, kd_eqs=kd)
    km.kanes_equations(bodies, loads)
    q_plain = [sp.Symbol(str(x.func), real=True) for x in qs]
    u_plain = [sp.Symbol(str(x.func), real=True) for x in us]
    plain = dict(zip(us, u_plain)) | dict(zip(qs, q_plain))
    M = me.msubs(km.mass_matrix, plain)
    bias = -me.msubs(km.forcing, plain)
    return Equations(q_plain, u_plain, M + _armatures(mech),
                     bias + _passive(mech, q_plain, u_plain))


def _armatures(mech: Mechanism):
    """The diagonal of armatures, one per velocity (a ball's on its three)."""
    import sympy as sp

    return sp.diag(*[mech.expression(j.armature) for j in mech.joints for _ in _names(j)[1]])


def _passive(mech: Mechanism, q, u):
    """d u + k (q - q_ref) per velocity (springs on hinges and slides only)."""
    import sympy as sp

    out, i, p = [], 0, 0
    for j in mech.joints:
        n_pos, n_vel = (len(x) for x in _names(j))
        d = mech.expression(j.damping)
        for k in range(n_vel):
            out.append(d * u[i + k])
        if isinstance(j, (Hinge, Slide)) and mech.expression(j.stiffness) != 0:
            out[-1] += mech.expression(j.stiffness) * (q[p] - mech.expression(j.springref))
        i, p = i + n_vel, p + n_pos
    return sp.Matrix(out)


def random_state(model, rng: np.random.Generator) -> tuple:
    """qpos, qvel: hinges and slides U(-1, 1), quaternions uniform on the sphere, a free
    joint's position U(-1, 1) m, every velocity U(-1, 1)."""
    import mujoco

    qpos = rng.uniform(-1, 1, model.nq)
    for j in range(model.njnt):
        a, kind = model.jnt_qposadr[j], model.jnt_type[j]
        start = a + 3 if kind == mujoco.mjtJoint.mjJNT_FREE else a
        if kind in (mujoco.mjtJoint.mjJNT_FREE, mujoco.mjtJoint.mjJNT_BALL):
            quat = rng.normal(size=4)
            qpos[start:start + 4] = quat / np.linalg.norm(quat)
    return qpos, rng.uniform(-1, 1, model.nv)


def crosscheck(mech: Mechanism, values: dict | None = None, *, states: int = 20,
               seed: int = 0) -> dict:
    """Kane's M and bias against MuJoCo's (``mj_fullM``, ``qfrc_bias - qfrc_passive``) and
    the numeric tree against MuJoCo, on the description's MJCF at ``values`` (default
    the parameters' defaults): ``positions`` (nq), ``dofs`` (nv), the worst
    ``mass_matrix_rel_err`` and ``bias_rel_err`` (``crosscheck.relative_errors``),
    ``numeric`` (``numeric.check``'s document), ``tolerance``, ``passed``."""
    import mujoco
    import sympy as sp

    from ..systems import mjcf_util as mu
    from . import mjcf, numeric

    values = values or {p.name: p.default for p in mech.parameters}
    model = mu.compile_model(mjcf.build(mech, values, quaternions=True))
    eq = equations(mech)
    swap = {mech.symbols()[k]: v for k, v in values.items()}
    M = sp.lambdify(eq.q, eq.M.xreplace(swap), "numpy")
    bias = sp.lambdify(eq.q + eq.u, eq.bias.xreplace(swap), "numpy")
    data, rng = mujoco.MjData(model), np.random.default_rng(seed)
    m_err = b_err = 0.0
    full = np.zeros((model.nv, model.nv))
    for _ in range(states):
        data.qpos[:], data.qvel[:] = random_state(model, rng)
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, full)
        ours_M = np.array(M(*data.qpos), float)
        ours_b = np.ravel(np.array(bias(*data.qpos, *data.qvel), float))
        G = np.ravel(np.array(bias(*data.qpos, *np.zeros(model.nv)), float))
        m, b = relative_errors(full, data.qfrc_bias - data.qfrc_passive, ours_M, ours_b - G, G)
        m_err, b_err = worst(m_err, m), worst(b_err, b)
    tree = numeric.check(model, states=states, seed=seed)
    return {"positions": model.nq, "dofs": model.nv, "states": states,
            "mass_matrix_rel_err": m_err, "bias_rel_err": b_err, "numeric": tree,
            "tolerance": MUJOCO_TOLERANCE,
            "passed": bool(m_err <= MUJOCO_TOLERANCE and b_err <= MUJOCO_TOLERANCE
                           and tree["passed"])}
