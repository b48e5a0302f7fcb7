"""The controlled-Lagrangian laws of [19] for the cart-pole and the rotary pendulum
(thesis sections 4.1.3-4.1.4, 4.2.3-4.2.4 and 4.3.1).

Both laws have one shape. With alpha, beta, lambda, D the system's constants
(cart-pole, eqs 4.1.14-4.1.17: alpha = m_p l^2, beta = m_p l, lambda = m_p + m_c,
D = -m_p g l; rotary pendulum, eqs 4.2.15-4.2.19: alpha = m_p l^2,
beta = m_p l R, lambda = (m_p + m_a) R^2, D = -m_p g l), gains kappa, epsilon,
xi and c [1/s], the base coordinate s (x or phi) and the pendulum angle theta,

    p   = beta/lambda (kappa + (xi - 1)/xi),                       (4.1.17, 4.2.17)
    B   = (alpha - beta^2 cos^2 theta / lambda) / xi,              (4.1.16, 4.2.18)
    u_d = c lambda (s' + p cos(theta) theta'),                     (4.1.15, 4.2.19)
    u   = [kappa beta sin(theta) (alpha theta'^2 + D cos(theta))
           - B epsilon D lambda^2 s / beta^2 + B u_d
           - kappa beta F_alpha cos(theta)]
          / (alpha - beta^2 (kappa + 1) cos^2 theta / lambda),     (4.1.14, 4.2.15)

with F_alpha = alpha sin(theta) cos(theta) phi'^2 for the rotary pendulum
(eq 4.2.16) and 0 for the cart. The dimensionless laws (4.1.22, 4.2.30) are
the same expression with alpha = beta = 1, lambda = lambda_N = 1 + k1, D = -1,
the dimensionless coordinates and rates, c replaced by gamma c, and F_alpha by
k2^2 sin cos rho'^2 (eq 4.2.28): dividing the full law by the input scale
(m_p l resp. m_p l R over gamma^2) gives exactly that. The morphed law
(4.3.5-4.3.8) is the dimensionless one at k2 = 0, which is the cart-pole's
(4.1.22).

The rotary pendulum adds u1 = -alpha sin cos phi' theta' + alpha sin^2 phi''
(eq 4.2.14), which needs the arm acceleration that the input itself causes.
``exact`` solves tau = u1(phi''(tau)) + u2 for tau, phi'' = a + b tau being
linear in tau by the equations of motion; ``predictor`` is Appendix D.2's
MATLAB: phi'' is the acceleration u2 alone would cause.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from morphval.errors import GAIN_MAGNITUDE, InputError, real
from morphval.systems.base import System

from . import register
from .base import Controller, EnergyShaping, cos, guard, sin


@dataclass(frozen=True)
class CLGains:
    """kappa, epsilon, xi unitless; c in 1/s. Defaults: section 4.1.5 (cart-pole)."""

    kappa: float = 20.0
    epsilon: float = 1e-5
    xi: float = -0.02
    c: float = 0.015

    def __post_init__(self):
        for name in ("kappa", "epsilon", "xi", "c"):
            object.__setattr__(self, name, real(f"gains.{name}", getattr(self, name),
                                                lo=-GAIN_MAGNITUDE, hi=GAIN_MAGNITUDE))
        if self.xi == 0:
            raise InputError("gains.xi", "must be nonzero (eqs 4.1.16-4.1.17 divide by it), got 0")


#: section 4.2.5: the rotary pendulum's gains (kappa = 25, as in [19])
ROTARY_GAINS = CLGains(kappa=25.0)


class Shaping:
    """The common law (module docstring), eqs 4.1.14-4.1.17 / 4.2.15-4.2.19 / 4.1.22 /
    4.2.30, for one set of constants (alpha, beta, lambda, D), gains and c: the
    products of constants are taken once here, since the law runs at every step."""

    def __init__(self, alpha, beta, lam, D, gains: CLGains, c):
        k = gains
        self.alpha, self.D, self.kappa_beta = alpha, D, k.kappa * beta
        p = beta / lam * (k.kappa + (k.xi - 1) / k.xi)                     # 4.1.17
        self.B0, self.B2 = alpha / k.xi, beta ** 2 / (lam * k.xi)          # B = B0 - B2 cos^2
        self.c_lam, self.c_lam_p = c * lam, c * lam * p                    # 4.1.15
        self.potential = k.epsilon * D * lam ** 2 / beta ** 2
        self.d2 = beta ** 2 * (k.kappa + 1) / lam                          # 4.1.14's denominator

    def input(self, s, s_d, theta, theta_d, F_alpha=0.0):
        """u of eq 4.1.14 (4.2.15) at base coordinate s and pendulum angle theta."""
        c_th, s_th = cos(theta), sin(theta)
        c2 = c_th * c_th
        B = self.B0 - self.B2 * c2                                         # 4.1.16
        u_d = self.c_lam * s_d + self.c_lam_p * c_th * theta_d             # 4.1.15
        numerator = (self.kappa_beta * (s_th * (self.alpha * theta_d * theta_d + self.D * c_th)
                                        - F_alpha * c_th)
                     - B * self.potential * s + B * u_d)
        return numerator / guard(self.alpha - self.d2 * c2, self.alpha, SHAPING)

    def denominator(self, theta):
        """The denominator of eqs 4.1.14 and 4.2.15: zero where the law is singular."""
        return self.alpha - self.d2 * cos(theta) ** 2


#: the name of eq 4.1.14's (4.2.15's) denominator
SHAPING = "alpha - beta^2 (kappa+1) cos^2(theta)/lambda"


def cl_desired_mass(constants, gains, c_th):
    """M_d = -M_c at cos(theta) = ``c_th`` (``morphval.studies.sufficient``), from the law's
    alpha, beta, lambda, D and gains; floats or sympy."""
    alpha, beta, lam, _ = constants
    k, xi = gains.kappa, gains.xi
    m12 = xi * (k + 1) * beta * c_th
    m22 = alpha + (k + 1) * (xi * (k + 1) - 1) * beta ** 2 * c_th ** 2 / lam
    return [[-xi * lam, -m12], [-m12, -m22]]


def cl_desired_potential(constants, gains, s, theta):
    """V_d = -D (1 - cos) - eps D lambda^2/(2 beta^2) (s + p sin)^2
    (``morphval.studies.sufficient``), sympy."""
    import sympy as sp

    _, beta, lam, D = constants
    p = beta / lam * (gains.kappa + (gains.xi - 1) / gains.xi)                # eq 4.1.17
    return (-D * (1 - sp.cos(theta))
            - gains.epsilon * D * lam ** 2 / (2 * beta ** 2) * (s + p * sp.sin(theta)) ** 2)


class CartPoleCL(Controller):
    """Eq 4.1.14 (full) or 4.1.22 (dimensionless) on the cart-pole; q = (x, theta)."""

    name = "controlled_lagrangian"
    system = "cart_pole"

    def __init__(self, system: System, form: str = "full", gains: CLGains = CLGains()):
        if form not in ("full", "dimensionless"):
            raise InputError("form", f"the cart-pole's law has forms full and dimensionless, got {form!r}")
        self.form, self.gains = form, gains
        p = system.params
        if form == "full":
            self.constants = (p.m_p * p.l ** 2, p.m_p * p.l, p.m_p + p.m_c, -p.m_p * p.g * p.l)
            self.c = gains.c
        else:
            k = system.dimensionless_groups()
            self.constants = (1.0, 1.0, 1.0 + k.k1, -1.0)
            self.c = k.gamma * gains.c
        self.shaping = Shaping(*self.constants, gains, self.c)

    def inputs(self, t, q, qd):
        return (self.shaping.input(q[0], qd[0], q[1], qd[1]),)

    def denominators(self, q, qd) -> dict:
        """Where the law is singular: eq 4.1.14's denominator (``sim.monitors``)."""
        return {SHAPING: self.shaping.denominator(q[1])}


class RotaryPendulumCL(Controller):
    """Eqs 4.2.13-4.2.19 (full), 4.2.27-4.2.31 (dimensionless), 4.3.5-4.3.8 (morphed).

    q = (phi, theta) in full form, (rho, theta) otherwise. ``mode`` is
    ``exact`` or ``predictor`` (module docstring).
    """

    name = "controlled_lagrangian"
    system = "rotary_pendulum"
    #: M_d and V_d in (rho, theta) at the upright, M_d's interval along theta
    energy_shaping = EnergyShaping(("rho", "theta"), (0.0, 0.0), "theta")

    def __init__(self, system: System, form: str = "full", gains: CLGains = ROTARY_GAINS,
                 mode: str = "exact"):
        if mode not in ("exact", "predictor"):
            raise InputError("mode", f"must be exact or predictor, got {mode!r}")
        system.check_form(form)
        self.form, self.gains, self.mode = form, gains, mode
        p = system.params
        if form == "full":
            self.constants = (p.m_p * p.l ** 2, p.m_p * p.l * p.R, (p.m_p + p.m_a) * p.R ** 2,
                              -p.m_p * p.g * p.l)
            self.alpha_u1 = p.m_p * p.l ** 2                        # eq 4.2.14
            self.c = gains.c
        else:
            k = system.dimensionless_groups()
            self.constants = (1.0, 1.0, 1.0 + k.k1, -1.0)
            self.alpha_u1 = 0.0 if form == "morphed" else k.k2 ** 2  # eqs 4.2.29, 4.3.6
            self.c = k.gamma * gains.c
        self.shaping = Shaping(*self.constants, gains, self.c)

    def u2(self, q, qd, s_th, c_th):
        """Eq 4.2.15 (4.2.30, 4.3.7): the stabilizing part."""
        F_alpha = self.alpha_u1 * s_th * c_th * qd[0] ** 2           # eqs 4.2.16, 4.2.28
        return self.shaping.input(q[0], qd[0], q[1], qd[1], F_alpha)

    def arm_response(self, qd, s_th, c_th):
        """(phi'' at tau = 0, d phi''/d tau): the first row of M^-1 (B tau - h), with
        M and h = C q' + G of eqs 4.2.5-4.2.7 (4.2.11-4.2.12) in the law's constants:
        M = [[lambda + a sin^2, beta cos], [beta cos, alpha]], a = ``alpha_u1``,
        h = (2 a sin cos phi' theta' - beta sin theta'^2, -a sin cos phi'^2 + D sin)."""
        alpha, beta, lam, D = self.constants
        a, (phi_d, theta_d) = self.alpha_u1, qd
        m11, m12 = lam + a * s_th * s_th, beta * c_th
        h1 = (2 * a * c_th * phi_d - beta * theta_d) * s_th * theta_d
        h2 = (D - a * c_th * phi_d * phi_d) * s_th
        det = m11 * alpha - m12 * m12
        return (m12 * h2 - alpha * h1) / det, alpha / det

    def inputs(self, t, q, qd):
        s_th, c_th = sin(q[1]), cos(q[1])
        u2 = self.u2(q, qd, s_th, c_th)
        if self.alpha_u1 == 0.0:
            return (u2,)
        a_s2 = self.alpha_u1 * s_th * s_th
        damping = -self.alpha_u1 * s_th * c_th * qd[0] * qd[1]
        drift, gain = self.arm_response(qd, s_th, c_th)
        if self.mode == "predictor":                                 # Appendix D.2
            return (u2 + damping + a_s2 * (drift + gain * u2),)
        denominator = guard(1.0 - a_s2 * gain, 1.0, EXACT_U1)
        return ((u2 + damping + a_s2 * drift) / denominator,)

    def denominators(self, q, qd) -> dict:
        """Where the law is singular: eq 4.2.15's denominator and, for the exact u1,
        the solve for the arm acceleration (``sim.monitors``)."""
        out = {SHAPING: self.shaping.denominator(q[1])}
        if self.alpha_u1 != 0.0 and self.mode == "exact":
            s_th, c_th = sin(q[1]), cos(q[1])
            out[EXACT_U1] = 1.0 - self.alpha_u1 * s_th ** 2 * self.arm_response(qd, s_th, c_th)[1]
        return out


    def desired_mass(self, angle):
        """M_d = -M_c at theta = ``angle`` (``cl_desired_mass``)."""
        return np.array(cl_desired_mass(self.constants, self.gains, math.cos(angle)), float)

    def desired_potential(self, q):
        return cl_desired_potential(self.constants, self.gains, *q)

    def symbolic_shaping(self, base, family, epsilon):
        """The dimensionless law's constants (eqs 4.2.27-4.2.31: 1, 1, 1 + k1, -1) hold no
        k2 = l/R = ``epsilon``: the rotary pendulum's M_d and V_d at any R."""
        import sympy as sp

        k1 = base.group_symbols("dimensionless").k1
        constants = (1, 1, 1 + k1, -1)
        return (sp.Matrix(cl_desired_mass(constants, self.gains, 1)),
                lambda q: cl_desired_potential(constants, self.gains, *q),
                {k1: base.dimensionless_groups().k1})


#: the name of the exact u1's denominator
EXACT_U1 = "1 - alpha sin^2(theta) dphi''/dtau"


@register("cart_pole", "controlled_lagrangian")
def _cart_pole(system, form, gains=None):
    return CartPoleCL(system, form, gains or CLGains())


@register("rotary_pendulum", "controlled_lagrangian")
def _rotary_pendulum(system, form, gains=None, family=None):
    system.family(family)  # the morphed law is the same for every family
    return RotaryPendulumCL(system, form, gains or ROTARY_GAINS, "exact")


@register("rotary_pendulum", "controlled_lagrangian_predictor")
def _rotary_pendulum_predictor(system, form, gains=None, family=None):
    system.family(family)
    return RotaryPendulumCL(system, form, gains or ROTARY_GAINS, "predictor")
