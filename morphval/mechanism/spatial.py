"""The kinetic and potential energy of a described mechanism in three dimensions.

A description with a 3-D feature (``Mechanism.spatial``: a joint's ``axis``, a body
with several joints, a full inertia tensor) is derived here, by
``sympy.physics.mechanics`` (Kane & Levinson, *Dynamics: Theory and Applications*,
1985, chapters 1-2: reference frames, points, velocities, angular velocities and
inertia dyadics), rather than by the planar kinematics of ``derive``. The frames are
MuJoCo's (``description``'s module docstring): the world's ``N`` has z up, and a body's
frame is placed as MuJoCo places it (``mj_kinematics``):

* its first joint puts the body's origin at ``at`` of the parent's frame (x along,
  z across) and turns it by the hinge's ``zero`` about the parent's -y, the
  orientation R(z) the MJCF gives as the body's ``xyaxes``;
* then each of its joints in turn: a hinge turns the body's frame by +-q about its
  axis b (``Frame.orient_axis``), a slide moves its origin by q along b, where b, in
  the body's frame as the earlier joints left it, is R(z)^T a for the axis a the
  description states in the parent's frame (``axis_in_body``), which is MuJoCo's
  joint axis; both through the body's origin.

With v_c the velocity of a body's mass centre and w its angular velocity in the world,
I its centroidal inertia dyadic (``inertia_dyadic``: isotropic, principal moments in a
turned frame, or six components, in the body's frame),

    T = sum_b (m_b v_c . v_c + w . I . w) / 2,    V = sum_b m_b g z(c_b),

with v_c and w in the body's own frame (``to_matrix``: only the rotations between the
frames on the path enter, not the tree's absolute turn), in the plain symbols q, q' of
``lagrange.coordinates`` (the coordinates are sympy's
``dynamicsymbols`` while the velocities are formed, then replaced). ``derive`` adds
the armatures, springs, input map and dampers as for a planar description and hands
T and V to ``lagrange.Lagrangian``.
"""
from __future__ import annotations

from .description import WORLD, Hinge, Link, Mechanism


def _sign(sense: str) -> int:
    return 1 if sense == "ccw" else -1


def body_zero(mech: Mechanism, body: str):
    """The ``zero`` turn of ``body``'s first joint (0 for a slide)."""
    first = mech.parent_joint(body)
    return mech.expression(first.zero) if isinstance(first, Hinge) else 0


def axis_in_body(mech: Mechanism, j, zero):
    """The joint's axis b in the body's frame (MuJoCo's joint axis, not normalized): the
    stated axis a (default: the plane's normal (0, -1, 0) for a hinge, (cos d, 0, sin d)
    for a slide of direction d), turned back by the body's ``zero``, b = R(z)^T a."""
    import sympy as sp

    if j.axis is not None:
        a = [mech.expression(x, f"joint {j.coordinate!r}: axis") for x in j.axis]
    elif isinstance(j, Hinge):
        a = [0, -1, 0]
    else:
        d = mech.expression(j.direction)
        a = [sp.cos(d), 0, sp.sin(d)]
    c, s = sp.cos(zero), sp.sin(zero)
    return [sp.sympify(x) for x in (c * a[0] + s * a[2], a[1], -s * a[0] + c * a[2])]


def inertia_dyadic(mech: Mechanism, body: Link, frame):
    """The centroidal inertia of ``body`` as a dyadic in its ``frame``: one number I (I
    times the unit dyadic), principal moments (A, B, C) about the axes of the unit
    quaternion ``inertia_frame`` (R diag(A, B, C) R^T, R its rotation matrix), or the six
    components (Ixx, Iyy, Izz, Ixy, Ixz, Iyz), the tensor's entries."""
    import sympy as sp
    import sympy.physics.mechanics as me

    where = f"body {body.name!r}: inertia"
    if not isinstance(body.inertia, (tuple, list)):
        I = mech.expression(body.inertia, where)
        return me.inertia(frame, I, I, I)
    values = [mech.expression(v, where) for v in body.inertia]
    if len(values) == 6:
        xx, yy, zz, xy, xz, yz = values
        return me.inertia(frame, xx, yy, zz, xy, yz, xz)
    R = quaternion_matrix([mech.expression(x) for x in body.inertia_frame or (1, 0, 0, 0)])
    full = R * sp.diag(*values) * R.T
    return me.inertia(frame, full[0, 0], full[1, 1], full[2, 2], full[0, 1], full[1, 2],
                      full[0, 2])


def quaternion_matrix(quat):
    """The rotation matrix of the quaternion (w, x, y, z), normalized (MuJoCo's
    ``mju_quat2Mat``), exact for exact entries."""
    import sympy as sp

    w, x, y, z = quat
    n = w ** 2 + x ** 2 + y ** 2 + z ** 2
    R = sp.Matrix([[w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
                   [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
                   [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z]])
    return R / n


def frames(mech: Mechanism, q) -> dict:
    """Body name -> (its ``ReferenceFrame``, the ``Point`` at its origin), placed by its
    joints (module docstring) in the coordinates ``q`` (functions of time)."""
    import sympy as sp
    import sympy.physics.mechanics as me

    world, origin = me.ReferenceFrame("N"), me.Point("O")
    origin.set_vel(world, 0)
    out = {WORLD: (world, origin)}
    for k, (j, x) in enumerate(zip(mech.joints, q)):
        zero = body_zero(mech, j.child)
        if mech.parent_joint(j.child) is j:
            frame, point = out[j.parent]
            where = f"joint {j.coordinate!r}: at"
            along, across = (mech.expression(v, where) for v in mech.attach(j))
            point = point.locatenew(f"P{k}", along * frame.x + across * frame.z)
            if zero != 0:
                frame = frame.orientnew(f"Z{k}", "Axis", (zero, -frame.y))
        else:
            frame, point = out[j.child]
        b = axis_in_body(mech, j, zero)
        axis = b[0] * frame.x + b[1] * frame.y + b[2] * frame.z
        if isinstance(j, Hinge):
            turned = me.ReferenceFrame(f"B{k}")
            turned.orient_axis(frame, axis, _sign(j.sense) * x)
            frame = turned
        else:
            point = point.locatenew(f"S{k}", x * axis / sp.sqrt(sum(c ** 2 for c in b)))
        out[j.child] = (frame, point)
    return out


def _centre(mech: Mechanism, body, frame, point):
    """The point at ``body``'s mass centre (its origin for a point mass)."""
    if not isinstance(body, Link):
        return point
    along, across = (mech.expression(v) for v in body.centre)
    return point.locatenew(f"{body.name}_c", along * frame.x + across * frame.z)


def mass_centres(mech: Mechanism, q) -> dict:
    """Body name -> its mass centre [x, y, z] in the world (z up), in the coordinates q."""
    placed = frames(mech, q)
    world, origin = placed[WORLD]
    return {b.name: list(_centre(mech, b, *placed[b.name]).pos_from(origin).to_matrix(world))
            for b in mech.bodies}


def energies(mech: Mechanism, q, qd) -> tuple:
    """T (without the armatures) and V (without the springs) of ``mech`` in the plain
    symbols ``q``, ``qd`` (module docstring)."""
    import sympy as sp
    import sympy.physics.mechanics as me

    t = me.dynamicsymbols._t
    moving = [sp.Function(str(x), real=True)(t) for x in q]
    placed = frames(mech, moving)
    world, origin = placed[WORLD]
    g = mech.expression(mech.gravity)
    T = V = sp.Integer(0)
    for body in mech.bodies:
        frame, point = placed[body.name]
        m = mech.expression(body.mass)
        point = _centre(mech, body, frame, point)
        if isinstance(body, Link):
            w = frame.ang_vel_in(world).to_matrix(frame)
            T += (w.T * inertia_dyadic(mech, body, frame).to_matrix(frame) * w)[0] / 2
        r = point.pos_from(origin)
        v = r.dt(world).to_matrix(frame)
        T += m * (v.T * v)[0] / 2
        V += m * g * r.dot(world.z)
    rates = {f.diff(t): v for f, v in zip(moving, qd)}
    plain = dict(zip(moving, q))
    return me.msubs(T, rates, plain), me.msubs(V, plain)
