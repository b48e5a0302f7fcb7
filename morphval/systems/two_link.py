"""Fully actuated two-link manipulator (thesis section 6.1, Figure 6.1); morphs to
the fully actuated cart-pole.

A two-link arm (see ``planar_arm``) with torques u1, u2 at both joints. q1 is
link 1's angle counterclockwise from +X, so that link 1's centre of mass is at
(Lc1 cos q1, Lc1 sin q1) (eqs 6.1.3-6.1.4); q2 is link 2's angle
counterclockwise relative to link 1. Defaults (Appendix F): m1 = 10 kg,
L1 = 1 m, Lc1 = 0.5 m, I1 = m1 L1^2/12, m2 = 5 kg, L2 = Lc2 = 1 m, I2 = 0.

Dimensionless coordinates (Table 6.1, section 6.3): with q1 = pi/2 + dq1,
rho = dq1 L1/L2 and q2, which morph to the fully actuated cart-pole's (rho,
theta) unchanged (section 6.4).
"""
from __future__ import annotations

import numpy as np

from . import mjcf_util as mu
from .base import BasinSettings
from .cart_pole_fa import CartPoleFA
from .planar_arm import PlanarArm, arm_params

TwoLinkParams = arm_params(
    "TwoLinkParams", "Two-link manipulator parameters (SI units), defaults of Appendix F.",
    m1=10.0, L1=1.0, Lc1=0.5, I1=10.0 / 12.0, m2=5.0, L2=1.0)


class TwoLink(PlanarArm):
    name = "two_link"
    title = "two-link manipulator"
    section = "6.1"
    Params = TwoLinkParams
    dimensionless_coordinates = ("rho", "q2")
    inputs = ("u1", "u2")
    state_ranges = ((-np.pi, np.pi), (-np.pi, np.pi))
    target = CartPoleFA
    target_signs = (1, 1)
    link_axis = (1, 0, 0)
    #: a torque at each joint
    actuated = ((1, 0), (0, 1))
    default_controller = "robust"
    closed_loop_state = (1.1, 0.0)
    #: the morphed law is slow (the thesis: ~70 s = 220 t/gamma to settle loosely); within
    #: the 2 % band of ``studies.verdict`` the arm at L1 = 1e4 m needs ~330: measured tail
    #: errors over the last fifth are 0.027 at 250, 0.0029 at 400 (a seven-fold margin)
    closed_loop_horizon = 400.0
    thesis = True
    #: Robust -> cart_pole_fa, measured on 2 cores. Fully actuated, the robust law
    #: stabilizes the whole box rho in [-5, 5], theta in [-3, 3] at every L1 from 0.5 m
    #: (the tip family's least) and on the target; at coarse steps large errors fail where
    #: they do not at 1 ms (|rho0| = 40 at L1 = 0.5 m and 30 ms), so the box stays at +-5.
    #: *Horizon 450 t/gamma*: the morphed law is the slow one (-0.0185 per t/gamma); on
    #: 21 x 21 states at 60 ms the cart's fraction is 65 % at 340, 86 % at 360 and 100 %
    #: from 380 (L1 = 100 m: 100 % from 340). *Timestep 60 ms* (0.19 t/gamma): the verdicts
    #: of 1 ms on 21 states at L1 = 0.5, 1, 10, 100 m and on the target (also at 50 and
    #: 80 ms); at 100 ms L1 = 1 m fails. Values L1 = 0.5 to 100 m. 10^4 states x 10 values
    #: (and the target's): 497 s.
    basin = BasinSettings(((-5.0, 5.0), (-3.0, 3.0)), 450.0, 0.06, (-0.3, 2.0))

    # ---- full form, eqs 6.1.13-6.1.16 (M and C in planar_arm) -------------
    @staticmethod
    def gravity(p, q, xp):
        """Eq 6.1.15."""
        q1, q2 = q
        return [[p.g * (p.m2 * p.Lc2 * xp.cos(q1 + q2) + (p.L1 * p.m2 + p.Lc1 * p.m1) * xp.cos(q1))],
                [p.g * p.m2 * p.Lc2 * xp.cos(q1 + q2)]]

    @staticmethod
    def input_matrix(p, xp):
        """Eq 6.1.16."""
        return [[1, 0], [0, 1]]

    # ---- dimensionless form, Table 6.1 and eqs 6.3.13-6.3.16 -------------
    @staticmethod
    def scaling_terms(p, xp):
        """rho = (q1 - pi/2) L1/L2; rows divided by L1 m2 L2 and m2 L2^2 (Table 6.1)."""
        gamma2 = p.L2 / p.g
        return dict(S=[p.L1 / p.L2, 1], q0=[xp.pi / 2, 0],
                    s_u=[gamma2 / (p.m2 * p.L2 * p.L1), gamma2 / (p.m2 * p.L2 ** 2)],
                    E=[1 / (p.m2 * p.L1 * p.L2), 1 / (p.m2 * p.L2 ** 2)])

    @staticmethod
    def mass_matrix_n(k, q, xp):
        """Eq 6.3.13."""
        rho, q2 = q
        m12 = xp.cos(q2) + k.k2
        return [[2 * k.k2 * xp.cos(q2) + 1 + k.k2 ** 2 + k.k9 ** 2 * k.k1 + k.k8, m12], [m12, 1]]

    @staticmethod
    def coriolis_matrix_n(k, q, qd, xp):
        """Eq 6.3.14."""
        rho, q2 = q
        rho_d, q2_d = qd
        s2 = xp.sin(q2)
        return [[-k.k2 * s2 * q2_d, -s2 * (k.k2 * rho_d + q2_d)], [k.k2 * s2 * rho_d, 0]]

    @staticmethod
    def gravity_n(k, q, xp):
        """Eq 6.3.15."""
        rho, q2 = q
        return [[-k.k2 * xp.sin(k.k2 * rho + q2) - (1 + k.k9 * k.k1) * xp.sin(k.k2 * rho)],
                [-xp.sin(k.k2 * rho + q2)]]

    @staticmethod
    def input_matrix_n(k, xp):
        """Eq 6.3.16."""
        return [[1, 0], [0, 1]]

    # ---- morphed form, eqs 6.4.3-6.4.6, in (rho, theta = q2) ---------------
    @staticmethod
    def mass_matrix_m(k, q, xp):
        """Eq 6.4.3 (k1 is lim k1 k9^2 + k8 of the growth family)."""
        rho, theta = q
        return [[1 + k.k1, xp.cos(theta)], [xp.cos(theta), 1]]

    @staticmethod
    def coriolis_matrix_m(k, q, qd, xp):
        """Eq 6.4.4."""
        rho, theta = q
        rho_d, theta_d = qd
        return [[0, -xp.sin(theta) * theta_d], [0, 0]]

    @staticmethod
    def gravity_m(k, q, xp):
        """Eq 6.4.5."""
        rho, theta = q
        return [[0], [-xp.sin(theta)]]

    @staticmethod
    def input_matrix_m(k, xp):
        """Eq 6.4.6."""
        return [[1, 0], [0, 1]]

    # ---- MuJoCo model -------------------------------------------------------
    def mjcf(self, variant="joint"):
        """Shoulder at the origin, link 1 along +x at q1 = 0; motors on q1 and q2."""
        self.check_variant(variant)
        p = self.params
        root = mu.new_model(f"{self.name}_{variant}", p.g)
        q1, q2 = self.build_arm(root)
        mu.motor(root, "u1", q1)
        mu.motor(root, "u2", q2)
        return root
