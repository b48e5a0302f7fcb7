"""What the pendubot and the two-link arm share: a planar two-link arm.

Link 1 (m1, length L1, centre of mass Lc1 from the shoulder, centroidal
inertia I1) turns about a fixed shoulder through q1; link 2 (m2, L2, Lc2, I2)
turns about the elbow through q2, counterclockwise relative to link 1. Both
chapters' kinetic energy (eqs 5.1.1 and 6.1.1) gives the same M and C
(eqs 5.1.13-5.1.14 = 6.1.13-6.1.14); they differ in where q1 is measured from
and so in G, and in the inputs. By default the second link is a point mass,
Lc2 = L2 and I2 = 0 (eqs 6.1.17-6.1.20), which the dimensionless forms need.

I1 is centroidal: the equations add Lc1^2 m1 to it (the thesis's
Nomenclature calls it the inertia "about fixed axis of rotation", which the
equations and the Appendix E value I1 = m1 L1^2/12 contradict).

Growth families of L1 -> infinity (``TIP``, ``UNIFORM_ROD``): ``tip`` holds L1 - Lc1 and I1,
so k9 = Lc1/L1 -> 1 and k8 = I1/(m2 L1^2) -> 0 as the thesis assumes, and the
target's mass ratio is k1; ``uniform_rod`` keeps link 1 a uniform rod, Lc1 =
L1/2 and I1 = m1 L1^2/12, so k9 = 1/2, k8 = k1/12 and the target's mass ratio
is lim(k1 k9^2 + k8) = k1/3. Either way M11 - lim M11 = 2 k2 cos(q2) + O(k2^2)
(tip) or exactly 2 k2 cos(q2) + k2^2 (uniform rod), and G1 = O(k2 rho), so the
accelerations converge with order 1 in L1.
"""
from __future__ import annotations

import types
from dataclasses import dataclass, make_dataclass

from . import mjcf_util as mu
from .base import Framing, GrowthFamily, ParameterError, Params, System, param
from .cart_pole import CartPoleParams


@dataclass(frozen=True)
class ArmParams(Params):
    """Fields shared by both arms (``arm_params`` makes the classes).

    Lc2 left unset (None) means Lc2 = L2: the point-mass second link.
    """

    def derive(self):
        if self.Lc2 is None and isinstance(self.L2, (int, float)):
            object.__setattr__(self, "Lc2", self.L2)


def arm_params(cls_name, doc, *, m1, L1, Lc1, I1, m2, L2, Lc2=None, I2=0.0):
    """A frozen parameter dataclass of a two-link arm with these defaults."""
    fields = dict(
        m1=param(m1, "kg", "mass of link 1", minimum=0),
        L1=param(L1, "m", "length of link 1", minimum=0),
        Lc1=param(Lc1, "m", "shoulder to the centre of mass of link 1", minimum=0, inclusive=True),
        I1=param(I1, "kg m^2", "centroidal inertia of link 1", minimum=0, inclusive=True),
        m2=param(m2, "kg", "mass of link 2", minimum=0),
        L2=param(L2, "m", "length of link 2", minimum=0),
        Lc2=param(Lc2, "m", "elbow to the centre of mass of link 2 (default L2)", minimum=0),
        I2=param(I2, "kg m^2", "centroidal inertia of link 2", minimum=0, inclusive=True),
        g=param(9.81, "m/s^2", "acceleration of gravity", minimum=0),
    )
    cls = make_dataclass(cls_name, [(n, float, f) for n, f in fields.items()],
                         bases=(ArmParams,), frozen=True)
    cls.__doc__ = doc
    cls.__module__ = __name__
    return cls


def _tip_substitution(k, epsilon):
    """k2 = L2/L1 = epsilon, with L1 - Lc1 = delta L2 and I1 = iota m2 L2^2 held:
    k9 = 1 - delta epsilon, k8 = iota epsilon^2."""
    import sympy as sp

    delta, iota = sp.symbols("delta iota", positive=True)
    return {k.k2: epsilon, k.k9: 1 - delta * epsilon, k.k8: iota * epsilon ** 2}


def _uniform_rod_substitution(k, epsilon):
    """k2 = L2/L1 = epsilon with k9 = 1/2 and k8 = k1/12 (a uniform rod)."""
    import sympy as sp

    return {k.k2: epsilon, k.k9: sp.Rational(1, 2), k.k8: k.k1 / 12}


TIP = GrowthFamily(
    "tip", "L1 grows with L1 - Lc1 and I1 held, so k9 -> 1 and k8 -> 0 (the thesis's assumption)",
    expected_order=1, grow=lambda p, L1: p.replace(L1=L1, Lc1=L1 - (p.L1 - p.Lc1)),
    substitution=_tip_substitution, rules={"Lc1": "L1 - e1"}, held={"e1": ("m", "L1 - Lc1")})
UNIFORM_ROD = GrowthFamily(
    "uniform_rod", "link 1 stays a uniform rod: Lc1 = L1/2, I1 = m1 L1^2/12",
    expected_order=1, grow=lambda p, L1: p.replace(L1=L1, Lc1=L1 / 2, I1=p.m1 * L1 ** 2 / 12),
    substitution=_uniform_rod_substitution, rules={"Lc1": "L1/2", "I1": "m1*L1**2/12"})


class PlanarArm(System):
    """Base of ``pendubot`` and ``two_link``."""

    coordinates = ("q1", "q2")
    families = (TIP, UNIFORM_ROD)
    growth_parameter = "L1"
    reference_length = "L2"
    reference_mass = "m2"
    framing = Framing(moving=(("body", "link2"), ("geom", "bob")), anchors=((0.0, 0.0, 0.0),),
                      front=("link2", "bob"))
    #: shoulder-frame direction of link 1 at q1 = 0 (pendubot: down; two-link: +x)
    link_axis = (0, 0, -1)

    @classmethod
    def link_direction(cls, angle):
        """The unit vector (X, Y) of a link at ``angle`` in the thesis's plane (sympy)."""
        import sympy as sp

        x, _, z = cls.link_axis
        return [x * sp.cos(angle) - z * sp.sin(angle), z * sp.cos(angle) + x * sp.sin(angle)]

    @classmethod
    def lagrangian(cls, p):
        """Eqs 5.1.1-5.1.10 and 6.1.1-6.1.10: link 1's centre Lc1 along its direction
        at q1, link 2's L1 along it plus Lc2 along the direction at q1 + q2; the
        input map from the joints the torques act on."""
        import sympy as sp

        from .lagrange import Lagrangian, coordinates, speed2

        q, qd = coordinates("q1", "q2")
        e1, e12 = cls.link_direction(q[0]), cls.link_direction(q[0] + q[1])
        c1 = [p.Lc1 * a for a in e1]
        c2 = [p.L1 * a + p.Lc2 * b for a, b in zip(e1, e12)]
        T = (p.I1 * qd[0] ** 2 + p.m1 * speed2(c1, q, qd) + p.m2 * speed2(c2, q, qd)
             + p.I2 * (qd[0] + qd[1]) ** 2) / 2
        V = p.m1 * p.g * c1[1] + p.m2 * p.g * c2[1]
        return Lagrangian(q, qd, T, V, sp.Matrix(cls.actuated))

    @staticmethod
    def mass_matrix(p, q, xp):
        """Eqs 5.1.13 and 6.1.13."""
        q1, q2 = q
        c2 = xp.cos(q2)
        m11 = (2 * p.Lc2 * p.L1 * c2 + p.L1 ** 2 + p.Lc2 ** 2) * p.m2 + p.Lc1 ** 2 * p.m1 + p.I1 + p.I2
        m12 = (p.L1 * c2 + p.Lc2) * p.m2 * p.Lc2 + p.I2
        return [[m11, m12], [m12, p.Lc2 ** 2 * p.m2 + p.I2]]

    @staticmethod
    def coriolis_matrix(p, q, qd, xp):
        """Eqs 5.1.14 and 6.1.14."""
        q1, q2 = q
        q1_d, q2_d = qd
        h = p.m2 * p.L1 * p.Lc2 * xp.sin(q2)
        return [[-h * q2_d, -h * (q1_d + q2_d)], [h * q1_d, 0]]

    def check_dimensionless(self):
        p = self.params
        if p.Lc2 != p.L2 or p.I2 != 0:
            raise ParameterError(
                "Lc2", "the dimensionless form (sections 5.1.2, 6.3) needs a point-mass "
                f"second link, Lc2 = L2 and I2 = 0; got Lc2 = {p.Lc2:g}, L2 = {p.L2:g}, I2 = {p.I2:g}")

    @staticmethod
    def dimensionless_assumptions(p):
        """The point-mass second link of the dimensionless forms: Lc2 = L2, I2 = 0."""
        return {p.Lc2: p.L2, p.I2: 0}

    def extra_parameter_sets(self):
        """A distributed second link (Lc2 != L2, I2 > 0), which the full form allows."""
        p = self.params
        return [p.replace(Lc2=0.6 * p.L2, I2=p.m2 * p.L2 ** 2 / 12)]

    @staticmethod
    def groups(p, xp):
        """Tables 5.1 and 6.1."""
        return dict(k1=p.m1 / p.m2, k2=p.L2 / p.L1, k8=p.I1 / (p.m2 * p.L1 ** 2),
                    k9=p.Lc1 / p.L1, gamma=xp.sqrt(p.L2 / p.g))

    # ---- morphing ---------------------------------------------------------
    def morphed_group_names(self):
        return ("k1",)

    def morphed_values(self, k, family=None):
        """The target's k1 is lim (k1 k9^2 + k8) (``cart_mass_ratio``)."""
        return {k.k1: k.k1 * k.k9 ** 2 + k.k8}

    def cart_mass_ratio(self, family=None) -> float:
        """lim (k1 k9^2 + k8) as L1 grows under ``family``: the target's m_c/m_p."""
        k1 = self.params.m1 / self.params.m2
        return k1 if self.family(family) == "tip" else k1 / 3

    def morphed_groups(self, family=None):
        return types.SimpleNamespace(k1=self.cart_mass_ratio(family))

    def target_params(self, family=None):
        p = self.params
        return CartPoleParams(m_c=p.m2 * self.cart_mass_ratio(family), m_p=p.m2, l=p.L2, g=p.g)

    # ---- MuJoCo model -------------------------------------------------------
    def build_arm(self, root):
        """Shoulder hinge ``q1`` at the origin, elbow hinge ``q2``, both counterclockwise."""
        p = self.params
        ax = self.link_axis
        along = lambda d: tuple(d * a for a in ax)  # noqa: E731
        link1 = root.worldbody.add("body", name="link1")
        q1 = link1.add("joint", name="q1", type="hinge", axis=mu.CCW)
        mu.rigid_inertia(link1, along(p.Lc1), p.m1,
                         max(p.I1, mu.point_inertia(p.m1, p.L1)))
        mu.visual(link1, name="link1", type="capsule", fromto=(0, 0, 0) + along(p.L1),
                  size=(0.02 * p.L1,), rgba=(0.3, 0.5, 0.8, 1))
        link2 = link1.add("body", name="link2", pos=along(p.L1))
        q2 = link2.add("joint", name="q2", type="hinge", axis=mu.CCW)
        mu.rigid_inertia(link2, along(p.Lc2), p.m2,
                         max(p.I2, mu.point_inertia(p.m2, p.L2)))
        mu.visual(link2, name="link2", type="capsule", fromto=(0, 0, 0) + along(p.L2),
                  size=(0.02 * p.L2,), rgba=(0.8, 0.8, 0.8, 1))
        mu.visual(link2, name="bob", type="sphere", pos=along(p.Lc2), size=(0.08 * p.L2,),
                  rgba=(0.8, 0.2, 0.2, 1))
        return q1, q2
