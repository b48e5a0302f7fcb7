"""The IDA-PBC law of [24] for the pendubot (thesis section 5.2): full,
dimensionless and morphed.

Full law (eqs 5.2.1-5.2.11), q = (q1, q2) as in ``morphval.systems.pendubot``,
p = M q' (eq 5.1.13), G = [1, 0]^T, J2 = [[0, j2], [-j2, 0]] with
j2 = p^T M_d^-1 alpha:

    u = grad_1 V - [lambda1 grad_1 V_d + lambda2 (1/2 grad_2(p^T M_d^-1 p) + grad_2 V_d)]
        + j2 (d1 p2 - d3 p1)/Delta_d - k_v (d4 p1 - d2 p2)/Delta_d,          (5.2.1)

with c1 = m1 Lc1^2 + m2 L1^2 + I1, c2 = m2 Lc2^2 + I2, c3 = m2 L1 Lc2,
c4 = m1 Lc1 + m2 L1, c5 = m2 Lc2, M_d = k [[varphi, c1 - c2], [c1 - c2,
c3 cos(q2) - c2]] (5.2.2; the OCR's "d_2 = d_2" is d2 = d3) and
[lambda1, lambda2] the first row of M_d M^-1 (its second row is k [1, -2]).
It is what eq 2.12 gives: the closed loop is
p' = -M_d M^-1 grad_q H_d + (J2 - G k_v G^T) grad_p H_d, H_d = 1/2 p^T M_d^-1 p + V_d
(eq 2.7), which ``tests/test_controller_pendubot.py`` checks.

Dimensionless law (eqs 5.2.12-5.2.25), q = (rho, q2), q1 = pi - k2 rho, rates
with respect to t/gamma: tau_N = -gamma^2 u/(m2 L2 L1) = -u/(m2 L1 g) with
c_i = m2 L1^2 c_in (i = 1..3), c_i = m2 L1 c_in (i = 4, 5), M_d = m2 L1^2 M_dn,
p = (m2 L1 L2/gamma) p_n. So tau_N is minus the same expression in the c_in,
varphi_n, k_pn, k_vn, with g = 1 and a factor k2 on the two terms quadratic in
p (Appendix E.3's code). Against that code the printed text has two errors:

* eq 5.2.23 prints p_2n = -(cos q2 + c3n) rho' + k2 q2'; it is
  p_2n = -(c2n + c3n cos q2) rho' + k2 q2' = k2 (-(cos q2 + k2) rho' + q2');
* eq 5.2.25 prints k2 lambda_2n grad_2 V_dn; it is lambda_2n grad_2 V_dn
  (grad V_d scales like grad V, only p^T M_d^-1 p picks up k2).

Morphed law (eqs 5.2.26-5.2.31), q = (rho, theta), theta = -q2: as printed,

    tau_N = -2 k k_pn (pi - theta - q_d1) + k_vn cos(theta) rho'/(k (k1 + 1)),   (5.2.31)

i.e. 2 k k_pn theta + ... at q_d1 = pi. It is *not* the limit of the
dimensionless law as L1 grows: lambda_1n ~ 1/k2 and lambda_2n ~ 1/k2^2 (eq
5.2.30's lambda_1n = -k is wrong), so at fixed dimensionless gains tau_N grows
like k k_pn c1n^2 (q2 + pi - q_d1)/(k2^2 (c1n - cos^2 q2)); with the correct
p_2n (-> 0) the damping term vanishes in the limit too, and even from 5.2.26's
own step (d4n = 0, Delta_dn = -d2n^2) its sign is +p_2n/(k (k1 + 1)), not minus.
The law has no theta' feedback, so no sign of its damping term stabilizes the
cart-pole (the linearization's characteristic polynomial
k1 s^3 - b s^2 + (2 k k_pn - 1 - k1) s + b, b = k_vn/(k (k1 + 1)), always has
a root with positive real part): the thesis's "unstable" is structural.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from morphval.errors import GAIN_MAGNITUDE, InputError, real

from . import register
from .base import Controller, ControllerSingularity, EnergyShaping, cos, guard, sin


# --------------------------------------------------------------------------
@dataclass(frozen=True)
class IdaPbcGains:
    """Gains of the full law, section 5.3 (after [24]).

    varphi [kg m^2] and k [-] shape M_d (5.2.2); k_p [N m/rad] shapes V_d
    (5.2.3); k_v [N m s] is the damping injection on M_d^-1 p [1/s];
    q_d1 [rad] the desired q1 (pi: upright).
    """

    varphi: float = 500.0
    k: float = 0.0033
    k_p: float = 30.0
    k_v: float = 20.0
    q_d1: float = math.pi

    def __post_init__(self):
        _check_gains(self)


@dataclass(frozen=True)
class IdaPbcGainsN:
    """Gains of the dimensionless and morphed laws, section 5.3 (printed values)."""

    varphi_n: float = 125.0
    k: float = 0.0033
    k_pn: float = 1.5291
    k_vn: float = 1.1288

    def __post_init__(self):
        _check_gains(self)
    q_d1: float = math.pi


def _check_gains(gains) -> None:
    """Finite gains, k nonzero (V_d divides by it, eq 5.2.3)."""
    for f in dataclasses.fields(gains):
        object.__setattr__(gains, f.name, real(f"gains.{f.name}", getattr(gains, f.name),
                                               lo=-GAIN_MAGNITUDE, hi=GAIN_MAGNITUDE))
    if gains.k == 0:
        raise InputError("gains.k", "must be nonzero (V_d of eq 5.2.3 divides by it), got 0")


def dimensionless_gains(params, gains: IdaPbcGains = IdaPbcGains()) -> IdaPbcGainsN:
    """varphi_n = varphi/(m2 L1^2), k_pn = k_p/(m2 L1 g), k_vn = gamma k_v/(m2 L1^2)
    (section 5.2.2, after eqs 5.2.12, 5.2.17 and 5.2.25), gamma = sqrt(L2/g)."""
    p = params
    gamma = math.sqrt(p.L2 / p.g)
    return IdaPbcGainsN(varphi_n=gains.varphi / (p.m2 * p.L1 ** 2), k=gains.k,
                        k_pn=gains.k_p / (p.m2 * p.L1 * p.g),
                        k_vn=gamma * gains.k_v / (p.m2 * p.L1 ** 2), q_d1=gains.q_d1)


@dataclass(frozen=True)
class Constants:
    """c1..c5 (section 5.2.1) or c1n..c5n (section 5.2.2, then g = 1)."""

    c1: float
    c2: float
    c3: float
    c4: float
    c5: float
    g: float


def constants(params) -> Constants:
    """c1..c5 of section 5.2.1 (any second link)."""
    p = params
    return Constants(c1=p.m1 * p.Lc1 ** 2 + p.m2 * p.L1 ** 2 + p.I1, c2=p.m2 * p.Lc2 ** 2 + p.I2,
                     c3=p.m2 * p.L1 * p.Lc2, c4=p.m1 * p.Lc1 + p.m2 * p.L1, c5=p.m2 * p.Lc2, g=p.g)


def constants_n(groups) -> Constants:
    """c1n = k1 k9^2 + 1 + k8, c2n = k2^2, c3n = k2, c4n = k1 k9 + 1, c5n = k2 (section 5.2.2)."""
    k = groups
    return Constants(c1=k.k1 * k.k9 ** 2 + 1 + k.k8, c2=k.k2 ** 2, c3=k.k2,
                     c4=k.k1 * k.k9 + 1, c5=k.k2, g=1.0)


# --------------------------------------------------------------------------
# The pieces, each valid for the c_i (full) and the c_in (dimensionless).
class Shaping:
    """M_d (eqs 5.2.2, 5.2.13) at constants ``c`` and gains k, varphi, and the terms of
    the law built on it, elementwise (floats or arrays of one shape). Every product of
    the constants and gains alone is computed once here (the law runs at every step of
    a rollout); each term then takes the same operations in the same order as the
    expression its docstring writes, so it is that expression to the bit."""

    def __init__(self, c: Constants, k: float, varphi: float):
        self.c, self.k, self.varphi = c, k, varphi
        self.d1, self.d23 = k * varphi, k * (c.c1 - c.c2)
        self.d23_sq = self.d23 * self.d23
        self.c1_c2, self.c1c2 = c.c1 - c.c2, c.c1 * c.c2
        self.c1_sq, self.c2_sq, self.c3_sq = c.c1 ** 2, c.c2 ** 2, c.c3 ** 2
        self.c2_varphi = c.c2 * varphi
        self.lam2_cos = c.c3 * (2 * c.c1 - 2 * c.c2 - varphi)
        self.base_c2 = (-2 * c.c1 + varphi) * c.c2
        self.det_m_scale = c.c1 * c.c2 + c.c3 ** 2
        self.base_scale = (c.c1 - c.c2) ** 2 + abs(varphi) * (c.c3 + c.c2)

    def entries(self, c_q2):
        """((d1, d2), (d3, d4)) of M_d at cos(q2) = ``c_q2``: d1 = k varphi,
        d2 = d3 = k (c1 - c2), d4 = k (c3 cos q2 - c2)."""
        return (self.d1, self.d23), (self.d23, self.k * (self.c.c3 * c_q2 - self.c.c2))

    def delta_d(self, c_q2):
        """det M_d = d1 d4 - d2 d3 at cos(q2) = ``c_q2``: zero where the law is singular."""
        return self.d1 * self.entries(c_q2)[1][1] - self.d23_sq

    def det_m(self, c_q2):
        """cos^2(q2) c3^2 - c1 c2 = -det M (M of eq 5.1.13 in the c_i), guarded."""
        return guard(c_q2 * c_q2 * self.c3_sq - self.c1c2, self.det_m_scale,
                     "cos^2(q2) c3^2 - c1 c2")

    def lambdas(self, c_q2):
        """lambda1, lambda2, the first row of M_d M^-1 (eqs 5.2.9-5.2.10, 5.2.20-5.2.21):
        lambda1 = k (cos(q2) c3 (c1 - c2) + c1 c2 - c2^2 - c2 varphi)/den and
        lambda2 = -k (c3 (2 c1 - 2 c2 - varphi) cos(q2) + c1^2 - c2^2 - c2 varphi)/den,
        den = ``det_m``."""
        den, k = self.det_m(c_q2), self.k
        lam1 = k * (c_q2 * self.c.c3 * self.c1_c2 + self.c1c2 - self.c2_sq - self.c2_varphi) / den
        lam2 = -k * (self.lam2_cos * c_q2 + self.c1_sq - self.c2_sq - self.c2_varphi) / den
        return lam1, lam2

    def grad2_pMdp(self, c_q2, s_q2, p):
        """d/dq2 (p^T M_d^-1 p) (eqs 5.2.11, 5.2.24) at cos, sin of q2:
        c3 ((c1 - c2) p1 - varphi p2)^2 sin(q2) / (k base^2), base = -Delta_d/k^2 =
        -cos(q2) c3 varphi + c2^2 + (varphi - 2 c1) c2 + c1^2."""
        c = self.c
        base = guard(-c_q2 * c.c3 * self.varphi + self.c2_sq + self.base_c2 + self.c1_sq,
                     self.base_scale, "(c1 - c2)^2 - varphi (c3 cos q2 - c2)")
        return c.c3 * (self.c1_c2 * p[0] - p[1] * self.varphi) ** 2 * s_q2 / (base * base * self.k)

    def input(self, k_p, k_v, q_d1, q1, q2, p, s=1.0):
        """u of eq 5.2.1 with p = M q'; in the c_in (g = 1), p_n and s = k2 it is
        -tau_N of eq 5.2.25 (module docstring)."""
        c, k = self.c, self.k
        c_q2, s_q2, s_q12 = cos(q2), sin(q2), sin(q1 + q2)
        d1, d23 = self.d1, self.d23
        d4 = k * (c.c3 * c_q2 - c.c2)
        d1d4 = d1 * d4
        delta_d = guard(d1d4 - self.d23_sq, abs(d1d4) + self.d23_sq, DELTA_D)   # d2 d3 = d23^2
        w = ((d4 * p[0] - d23 * p[1]) / delta_d, (-d23 * p[0] + d1 * p[1]) / delta_d)  # M_d^-1 p
        lam1, lam2 = self.lambdas(c_q2)
        a1, a2 = alphas(c, k, s_q2, lam1, lam2)
        j2 = w[0] * a1 + w[1] * a2                          # p^T M_d^-1 alpha (M_d symmetric)
        dVd1, dVd2 = _grad_Vd(c, k, k_p, q_d1, q1, q2, s_q12)
        return (grad_V1(c, sin(q1), s_q12)
                - (lam1 * dVd1 + lam2 * (dVd2 + s * 0.5 * self.grad2_pMdp(c_q2, s_q2, p)))
                + s * j2 * w[1] - k_v * w[0])


def mass_matrix_d(c: Constants, k: float, varphi: float, q2: float) -> np.ndarray:
    """M_d = [[d1, d2], [d3, d4]] (eqs 5.2.2, 5.2.13): d1 = k varphi,
    d2 = d3 = k (c1 - c2), d4 = k (c3 cos q2 - c2)."""
    return np.array(Shaping(c, k, varphi).entries(cos(q2)))


def desired_mass_matrix(params, gains: IdaPbcGains, q2: float) -> np.ndarray:
    """The full M_d (eq 5.2.2) at link-2 angle q2 [kg m^2]."""
    return mass_matrix_d(constants(params), gains.k, gains.varphi, q2)


def desired_mass_matrix_n(groups, gains_n: IdaPbcGainsN, q2: float) -> np.ndarray:
    """The dimensionless M_dn = M_d/(m2 L1^2) (eq 5.2.13)."""
    return mass_matrix_d(constants_n(groups), gains_n.k, gains_n.varphi_n, q2)


def desired_mass_matrix_m(k1: float, gains_n: IdaPbcGainsN) -> np.ndarray:
    """The limit of M_dn as L1 grows (eq 5.3.2): [[k varphi_n, k (k1+1)], [k (k1+1), 0]],
    indefinite (determinant -k^2 (k1+1)^2)."""
    return mass_matrix_d(Constants(k1 + 1, 0.0, 0.0, k1 + 1, 0.0, 1.0), gains_n.k,
                         gains_n.varphi_n, 0.0)


def lambdas(c: Constants, k: float, varphi: float, q2: float) -> tuple[float, float]:
    """lambda1, lambda2, the first row of M_d M^-1 (``Shaping.lambdas``)."""
    return Shaping(c, k, varphi).lambdas(cos(q2))


def alphas(c: Constants, k: float, s_q2: float, lam1: float, lam2: float) -> tuple:
    """alpha1 = c3 sin q2 (lambda1^2 + lambda1 lambda2) (eqs 5.2.7, 5.2.18) and
    alpha2 (eqs 5.2.8, 5.2.19), which is k c3 sin(q2) lambda2 by eq 5.2.10; ``s_q2`` is
    sin(q2) (the law takes each sine and cosine once)."""
    s = c.c3 * s_q2
    return s * (lam1 * lam1 + lam1 * lam2), s * k * lam2


def grad_V1(c: Constants, s_q1: float, s_q12: float) -> float:
    """grad_1 V = c4 g sin q1 + c5 g sin(q1 + q2) (eqs 5.2.4, 5.2.15), from the sines."""
    return c.g * (c.c4 * s_q1 + c.c5 * s_q12)


def grad_Vd(c: Constants, k: float, k_p: float, q_d1: float, q1: float, q2: float) -> tuple:
    """grad V_d of V_d = c5 g/k (cos(q1+q2) + 1) + k_p/2 (q2 + 2 q1 - (pi + q_d1))^2
    (eqs 5.2.3, 5.2.5-5.2.6; 5.2.16-5.2.17)."""
    return _grad_Vd(c, k, k_p, q_d1, q1, q2, sin(q1 + q2))


def _grad_Vd(c: Constants, k, k_p, q_d1, q1, q2, s_q12):
    shaped = -c.c5 * c.g / k * s_q12
    e = q2 + 2 * q1 - (math.pi + q_d1)
    return shaped + 2 * k_p * e, shaped + k_p * e


#: the name of M_d's determinant, the law's denominator
DELTA_D = "Delta_d = d1 d4 - d2 d3"


def shaped_input(c: Constants, k, varphi, k_p, k_v, q_d1, q1, q2, p, s=1.0) -> float:
    """u of eq 5.2.1 (``Shaping.input``)."""
    return Shaping(c, k, varphi).input(k_p, k_v, q_d1, q1, q2, p, s)


# --------------------------------------------------------------------------
class IdaPbcFull(Controller):
    """Eq 5.2.1 on the full pendubot: q = (q1, q2) [rad], q' [rad/s] -> u [N m]."""

    name, system, form = "ida_pbc", "pendubot", "full"

    def __init__(self, params, gains: IdaPbcGains = IdaPbcGains()):
        self.params, self.gains, self.c = params, gains, constants(params)
        self.shaping = Shaping(self.c, gains.k, gains.varphi)

    def momenta(self, q, qd) -> tuple:
        """p = M q' with M of eq 5.1.13 (in the c_i)."""
        c, c_q2 = self.c, cos(q[1])
        m12 = c.c2 + c.c3 * c_q2
        return ((c.c1 + c.c2 + 2 * c.c3 * c_q2) * qd[0] + m12 * qd[1],
                m12 * qd[0] + c.c2 * qd[1])

    def inputs(self, t, q, qd):
        g = self.gains
        return (self.shaping.input(g.k_p, g.k_v, g.q_d1, q[0], q[1], self.momenta(q, qd)),)

    def denominators(self, q, qd) -> dict:
        """Where the law is singular: det M_d (``sim.monitors``)."""
        return {DELTA_D: self.shaping.delta_d(cos(q[1]))}


def ida_desired_potential(c, gains_n, q1, q2):
    """V_dn of eqs 5.2.3, 5.2.16-5.2.17 in the c_in (g = 1), sympy."""
    import sympy as sp

    return (c.c5 / gains_n.k * (sp.cos(q1 + q2) + 1)
            + gains_n.k_pn / 2 * (q2 + 2 * q1 - (sp.pi + gains_n.q_d1)) ** 2)


class IdaPbcDimensionless(Controller):
    """Eq 5.2.25 (as corrected) on the dimensionless pendubot (5.1.29-5.1.32):
    q = (rho, q2), rates with respect to t/gamma -> tau_N = -gamma^2 u/(m2 L2 L1).

    ``groups`` has k1, k2, k8, k9 (``Pendubot.dimensionless_groups()``).
    """

    name, system, form = "ida_pbc", "pendubot", "dimensionless"
    #: M_dn and V_dn in (q1, q2) at the upright (pi, 0), M_dn's interval along q2
    energy_shaping = EnergyShaping(("q1", "q2"), (math.pi, 0.0), "q2")

    def __init__(self, groups, gains_n: IdaPbcGainsN = IdaPbcGainsN()):
        self.groups, self.gains, self.c = groups, gains_n, constants_n(groups)
        self.shaping = Shaping(self.c, gains_n.k, gains_n.varphi_n)

    def momenta(self, q, qd) -> tuple:
        """p_n = gamma p/(m2 L1 L2): eq 5.2.22 and eq 5.2.23 as corrected (Appendix E.3)."""
        c, k2, c_q2 = self.c, self.groups.k2, cos(q[1])
        return (-(c.c1 + c.c2 + 2 * c.c3 * c_q2) * qd[0] + (k2 + c_q2) * qd[1],
                -(c.c2 + c.c3 * c_q2) * qd[0] + k2 * qd[1])

    def inputs(self, t, q, qd):
        g, k2 = self.gains, self.groups.k2
        return (-self.shaping.input(g.k_pn, g.k_vn, g.q_d1, math.pi - k2 * q[0], q[1],
                                    self.momenta(q, qd), s=k2),)

    def denominators(self, q, qd) -> dict:
        """Where the law is singular: det M_dn (``sim.monitors``)."""
        return {DELTA_D: self.shaping.delta_d(cos(q[1]))}

    def desired_mass(self, angle):
        """M_dn of eq 5.2.13 at q2 = ``angle``."""
        return desired_mass_matrix_n(self.groups, self.gains, angle)

    def desired_potential(self, q):
        return ida_desired_potential(self.c, self.gains, *q)

    def symbolic_shaping(self, base, family, epsilon):
        """M_dn (eq 5.2.13) and V_dn with the groups written in epsilon = L2/L1."""
        import types

        import sympy as sp

        k = base.group_symbols("dimensionless")
        sub = base.growth_substitution(family, k, epsilon)
        groups = types.SimpleNamespace(**{n: sub.get(getattr(k, n), getattr(k, n))
                                          for n in ("k1", "k2", "k8", "k9")})
        c = constants_n(groups)
        return (sp.Matrix(mass_matrix_d(c, self.gains.k, self.gains.varphi_n, 0.0)),
                lambda q: ida_desired_potential(c, self.gains, *q),
                {k.k1: base.dimensionless_groups().k1})


class IdaPbcMorphed(Controller):
    """Eq 5.2.31 (from 5.2.26-5.2.30) on the morphed equations (5.1.37-5.1.40):
    q = (rho, theta), theta = -q2 -> tau_N. ``k1`` is the morphed mass ratio.

    ``damping_sign`` +1 is the printed law; -1 is the sign eq 5.2.26's own step
    gives (module docstring). Neither is the true limit of eq 5.2.25.
    """

    name, system, form = "ida_pbc", "pendubot", "morphed"

    def __init__(self, k1: float, gains_n: IdaPbcGainsN = IdaPbcGainsN(), damping_sign: float = 1.0):
        self.k1, self.gains, self.damping_sign = k1, gains_n, damping_sign
        self.d2n = guard(gains_n.k * (k1 + 1), 1.0, "d_2n = k (k1 + 1)")

    def inputs(self, t, q, qd):
        g = self.gains
        theta, rho_d = q[1], qd[0]
        lam1 = -g.k                                              # eq 5.2.30 (as printed)
        dVd1 = 2 * g.k_pn * (-theta + math.pi - g.q_d1)          # eq 5.2.28, q2 = -theta
        p2n = -cos(theta) * rho_d                                # eq 5.2.29
        damping = -self.damping_sign * g.k_vn * p2n / self.d2n   # eq 5.2.26
        return (lam1 * dVd1 + damping,)                          # grad_1 V_n = 0 (5.2.27)


@register("pendubot", "ida_pbc")
def for_system(system, form: str = "full", gains=None, family: str | None = None) -> Controller:
    """The law for a ``Pendubot`` in ``form``. ``gains``: IdaPbcGains (default: section
    5.3's), rescaled to the dimensionless ones at this system for the other forms,
    or IdaPbcGainsN for those forms, used as they are (held gains)."""
    system.check_form(form)
    gains = IdaPbcGains() if gains is None else gains
    if form == "full":
        if not isinstance(gains, IdaPbcGains):
            raise InputError("gains", f"the full IDA-PBC law takes IdaPbcGains, got {gains!r}")
        return IdaPbcFull(system.params, gains)
    gains_n = dimensionless_gains(system.params, gains) if isinstance(gains, IdaPbcGains) else gains
    if form == "dimensionless":
        return IdaPbcDimensionless(system.dimensionless_groups(), gains_n)
    return IdaPbcMorphed(system.cart_mass_ratio(family), gains_n)


__all__ = ["ControllerSingularity", "IdaPbcDimensionless", "IdaPbcFull", "IdaPbcGains",
           "IdaPbcGainsN", "IdaPbcMorphed", "constants", "constants_n", "desired_mass_matrix",
           "desired_mass_matrix_m", "desired_mass_matrix_n", "dimensionless_gains", "for_system"]
