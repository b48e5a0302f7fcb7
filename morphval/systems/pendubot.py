"""Pendubot (thesis section 5.1, Figure 5.1); morphs to the cart-pole.

A two-link arm (see ``planar_arm``) actuated at the shoulder only. q1 is link
1's angle counterclockwise from the downward vertical, so that link 1's centre
of mass is at (Lc1 sin q1, -Lc1 cos q1) (eqs 5.1.3-5.1.4); q2 is link 2's angle
counterclockwise relative to link 1. Input: the shoulder torque u. Defaults
(Appendix E): m1 = 2 kg, L1 = 2 m, Lc1 = 1 m, I1 = 0.667 kg m^2, m2 = 1 kg,
L2 = Lc2 = 0.5 m, I2 = 0.

Dimensionless coordinates (Table 5.1, section 5.1.2): with q1 = pi + dq1,
rho = -dq1 L1/L2 (the clockwise arc length of link 1's tip over L2) and q2.
The morph to the cart-pole maps (rho, q2) to (rho, theta = -q2) and multiplies
the second equation by -1 (section 5.1.4).
"""
from __future__ import annotations

import numpy as np

from . import mjcf_util as mu
from .base import BasinSettings
from .cart_pole import CartPole
from .planar_arm import PlanarArm, arm_params

PendubotParams = arm_params(
    "PendubotParams", "Pendubot parameters (SI units), defaults of Appendix E.",
    m1=2.0, L1=2.0, Lc1=1.0, I1=0.667, m2=1.0, L2=0.5)


class Pendubot(PlanarArm):
    name = "pendubot"
    title = "pendubot"
    section = "5.1"
    Params = PendubotParams
    dimensionless_coordinates = ("rho", "q2")
    inputs = ("u",)
    state_ranges = ((-np.pi, np.pi), (-np.pi, np.pi))
    target = CartPole
    target_signs = (1, -1)
    link_axis = (0, 0, -1)
    #: the shoulder torque acts on q1 alone
    actuated = ((1,), (0,))
    default_controller = "ida_pbc"
    closed_loop_state = (np.pi - 1.1, 1.1)
    thesis = True
    #: IDA-PBC -> cart_pole, measured on 2 cores. The full law's slowest mode is
    #: -0.002 +- 0.061 i per t/gamma at L1 = 2 m (time constant ~500 t/gamma, the
    #: scenarios' "113 s"): from every start it settles only after 2100-2400 t/gamma (six
    #: starts at 1 ms over 3000 t/gamma), so *horizon 4000 t/gamma* (its settle error at
    #: 3200 was 0.0137 against the band's 0.02; 4000 leaves a factor ~3). The law is stiff
    #: (modes of 16-22 per t/gamma): *timestep 5 ms* gives the verdicts of 1 ms on 36
    #: states at L1 = 2 m (3200 t/gamma) and on 64 at L1 = 7.15 m (4000), 10 ms does not
    #: (82 of 121 runs change). Box rho in [-5, 5], theta in [-1.5, 1.5] (the desired mass
    #: matrix is positive definite only for |q2| < 1.24 rad at L1 = 2 m); values L1 = 4 to
    #: 40 L2 (1.99 to 19.9 m); *grid 8*, as each basin costs ~180 000 ticks of ~0.3 ms of
    #: Python however few states run (the default run: 376 s). The morphed law 5.2.31
    #: stabilizes no state off the goal. At its settled horizon 10^4 states cannot run:
    #: at L1 = 2 m they took 235 s for 400 t/gamma (52 s for the first 100, in which a
    #: third diverge, then 61 s per 100), so ~2400 s for 4000 t/gamma per value whose law
    #: holds, six of its ten: ~4 hours (extrapolated). A shorter ``horizon`` is quick but
    #: settles nothing off the goal (read ``ok_fraction``).
    basin = BasinSettings(((-5.0, 5.0), (-1.5, 1.5)), 4000.0, 0.005, (0.6, 1.6), 8)

    # ---- full form, eqs 5.1.13-5.1.16 (M and C in planar_arm) -------------
    @staticmethod
    def gravity(p, q, xp):
        """Eq 5.1.15."""
        q1, q2 = q
        return [[p.g * (p.m2 * p.Lc2 * xp.sin(q1 + q2) + (p.L1 * p.m2 + p.Lc1 * p.m1) * xp.sin(q1))],
                [p.g * p.m2 * p.Lc2 * xp.sin(q1 + q2)]]

    @staticmethod
    def input_matrix(p, xp):
        """Eq 5.1.16."""
        return [[1], [0]]

    # ---- dimensionless form, Table 5.1 and eqs 5.1.29-5.1.32 -------------
    @staticmethod
    def scaling_terms(p, xp):
        """rho = -(q1 - pi) L1/L2; rows divided by -L1 m2 L2 and m2 L2^2 (Table 5.1)."""
        gamma2 = p.L2 / p.g
        return dict(S=[-p.L1 / p.L2, 1], q0=[xp.pi, 0], s_u=[-gamma2 / (p.m2 * p.L2 * p.L1)],
                    E=[-1 / (p.m2 * p.L1 * p.L2), 1 / (p.m2 * p.L2 ** 2)])

    @staticmethod
    def mass_matrix_n(k, q, xp):
        """Eq 5.1.29."""
        rho, q2 = q
        m12 = -(xp.cos(q2) + k.k2)
        return [[2 * k.k2 * xp.cos(q2) + 1 + k.k2 ** 2 + k.k9 ** 2 * k.k1 + k.k8, m12], [m12, 1]]

    @staticmethod
    def coriolis_matrix_n(k, q, qd, xp):
        """Eq 5.1.30."""
        rho, q2 = q
        rho_d, q2_d = qd
        s2 = xp.sin(q2)
        return [[-k.k2 * s2 * q2_d, s2 * (q2_d - k.k2 * rho_d)], [k.k2 * s2 * rho_d, 0]]

    @staticmethod
    def gravity_n(k, q, xp):
        """Eq 5.1.31."""
        rho, q2 = q
        return [[k.k2 * xp.sin(-k.k2 * rho + q2) + (1 + k.k9 * k.k1) * xp.sin(-k.k2 * rho)],
                [-xp.sin(-k.k2 * rho + q2)]]

    @staticmethod
    def input_matrix_n(k, xp):
        """Eq 5.1.32."""
        return [[1], [0]]

    # ---- morphed form, eqs 5.1.37-5.1.40, in (rho, theta = -q2) -------------
    @staticmethod
    def mass_matrix_m(k, q, xp):
        """Eq 5.1.37 (k1 is lim k1 k9^2 + k8 of the growth family)."""
        rho, theta = q
        return [[1 + k.k1, xp.cos(theta)], [xp.cos(theta), 1]]

    @staticmethod
    def coriolis_matrix_m(k, q, qd, xp):
        """Eq 5.1.38 as corrected (erratum: printed with +sin(theta) theta')."""
        rho, theta = q
        rho_d, theta_d = qd
        return [[0, -xp.sin(theta) * theta_d], [0, 0]]

    @staticmethod
    def gravity_m(k, q, xp):
        """Eq 5.1.39."""
        rho, theta = q
        return [[0], [-xp.sin(theta)]]

    @staticmethod
    def input_matrix_m(k, xp):
        """Eq 5.1.40."""
        return [[1], [0]]

    # ---- MuJoCo model -------------------------------------------------------
    def mjcf(self, variant="joint"):
        """Shoulder at the origin, link 1 hanging down at q1 = 0; motor on q1."""
        self.check_variant(variant)
        p = self.params
        root = mu.new_model(f"{self.name}_{variant}", p.g)
        q1, _ = self.build_arm(root)
        mu.motor(root, "u", q1)
        return root
