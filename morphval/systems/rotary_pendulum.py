"""Rotary pendulum (thesis section 4.2, Figure 4.3); morphs to the cart-pole.

An arm of radius R turns about a vertical axis through phi; its mass m_a is a
point mass at the tip. At the tip hangs a pendulum, a massless rod of length l
with a point mass m_p, swinging in the plane normal to the arm; theta is its
angle from upright, positive toward increasing phi, so that (eq 4.2.1)

    T = 1/2 m_p l^2 theta'^2 + 1/2 (m_p + m_a) R^2 phi'^2
        + m_p l R cos(theta) phi' theta' + 1/2 m_p l^2 sin^2(theta) phi'^2,
    V = m_p g l cos(theta).

Input: the arm torque tau_RP. As R grows with m_a, m_p, l fixed (family
``fixed``), k2 = l/R -> 0 and the dimensionless equations (4.2.11-4.2.12)
become the cart-pole's with rho = phi R/l. k2 enters only squared (in M11 and
both Coriolis terms), so the accelerations converge with order 2 in R.

Defaults: m_p = 0.14 kg and l = 0.215 m of the cart-pole, R = 1 m (Appendix
D.5); the arm mass is not given and is taken as the cart's, m_a = 0.44 kg, so
the morph's target is the thesis's cart-pole.
"""
from __future__ import annotations

import types
from dataclasses import dataclass

import numpy as np

from . import mjcf_util as mu
from .base import BasinSettings, Framing, GrowthFamily, Params, System, param
from .cart_pole import CartPole, CartPoleParams


@dataclass(frozen=True)
class RotaryPendulumParams(Params):
    m_a: float = param(0.44, "kg", "mass of the arm, a point mass at its tip", minimum=0)
    m_p: float = param(0.14, "kg", "mass of the pendulum bob", minimum=0)
    R: float = param(1.0, "m", "radius of the arm", minimum=0)
    l: float = param(0.215, "m", "length of the pendulum", minimum=0)
    g: float = param(9.81, "m/s^2", "acceleration of gravity", minimum=0)


class RotaryPendulum(System):
    name = "rotary_pendulum"
    title = "rotary pendulum"
    section = "4.2"
    Params = RotaryPendulumParams
    coordinates = ("phi", "theta")
    dimensionless_coordinates = ("rho", "theta")
    inputs = ("tau_RP",)
    state_ranges = ((-np.pi, np.pi), (-np.pi, np.pi))
    reference_length = "l"
    reference_mass = "m_p"
    framing = Framing(moving=(("body", "pole"), ("geom", "bob")), rotary=True)
    target = CartPole
    growth_parameter = "R"
    families = (GrowthFamily(
        "fixed", "R grows, m_a, m_p and l held", expected_order=2,
        grow=lambda p, R: p.replace(R=R), substitution=lambda k, epsilon: {k.k2: epsilon}),)
    target_signs = (1, 1)
    default_controller = "controlled_lagrangian"
    closed_loop_state = (1.0, 1.0)
    #: the law settles in ~40 s = 270 t/gamma
    closed_loop_horizon = 300.0
    thesis = True
    #: Controlled Lagrangian -> cart_pole, measured on 2 cores. The basin is a band
    #: |theta0| < theta_c at every rho0 (measured to +-100), theta_c ~ 1.16 rad, where the
    #: shaping law's denominator alpha - beta^2 (kappa+1) cos^2(theta)/lambda vanishes:
    #: outside it the run crosses the singularity. Box rho in [-10, 10], theta in
    #: [-1.5, 1.5]. *Horizon 450 t/gamma*: the slowest closed-loop mode is -0.023 per
    #: t/gamma (43 t/gamma); on a 21 x 21 grid the cart's stabilized fraction is 0.7 % at
    #: 150, 25 % at 300, 53 % at 350, 71.4 % at 400 and the same at 450, 500, 600 and 800
    #: (likewise at R = 1 m and 0.3 m; the box's rho range does not move the plateau:
    #: +-3, +-5, +-10 all reach it at 400); 450 is 1.125 times the plateau's start.
    #: *Timestep 30 ms* (0.20 t/gamma): against the models' 1 ms, on 57 states around the
    #: band's edge (theta0 0.4-1.3, rho0 -10, 0, 10) and 21 states across it, the verdicts
    #: differ only in that the edge moves in, 1.16 rad at 1 ms, 1.155 at 10 ms, 1.145 at
    #: 20 ms, 1.13 at 30 ms, identically for the cart and for R = 1 m (at 30 ms the edge is
    #: at 1.134 rad for the cart and for R = 0.8 to 200 m to a 0.5 mrad sweep's
    #: resolution), so 1 - IoU is unchanged; at 50 ms the sampled loop fails. Below
    #: R ~ 1 m a 30 ms hold changes the arm's verdicts (R = 0.45 m: 13 of 21 edge states),
    #: so the default values start at 5 l: R = 5 l to 500 l (1.08 to 108 m). Smaller arms
    #: need ``timestep=0.001``: at the models' 1 ms the band's edge (rho0 = 0, a 0.02 rad
    #: sweep) is at 0.56, 0.82, 1.04, 1.14 and 1.16 rad for R = 0.1, 0.15, 0.215, 0.3 and
    #: 0.45 m, the cart's at 1.16: the arm's basin is the cart's to 0.02 rad from
    #: R = 0.3 m (1.4 l) up, and shrinks below it. 10^4 states x 10 values (and the
    #: target's): 485 s.
    basin = BasinSettings(((-10.0, 10.0), (-1.5, 1.5)), 450.0, 0.03, (0.7, 2.7))

    @staticmethod
    def lagrangian(p):
        """Eqs 4.2.1-4.2.2: the arm tip at R (cos phi, sin phi, 0), the bob l from it
        in the plane normal to the arm, tilted by theta toward increasing phi."""
        import sympy as sp

        from .lagrange import Lagrangian, coordinates, speed2

        q, qd = coordinates("phi", "theta")
        phi, theta = q
        radial = sp.Matrix([sp.cos(phi), sp.sin(phi), 0])
        tangent = sp.Matrix([-sp.sin(phi), sp.cos(phi), 0])
        tip = p.R * radial
        bob = tip + p.l * sp.sin(theta) * tangent + p.l * sp.cos(theta) * sp.Matrix([0, 0, 1])
        T = (p.m_a * speed2(tip, q, qd) + p.m_p * speed2(bob, q, qd)) / 2
        V = p.m_p * p.g * bob[2]
        return Lagrangian(q, qd, T, V, sp.Matrix([[1], [0]]))

    # ---- full form, eqs 4.2.5-4.2.8 --------------------------------------
    @staticmethod
    def mass_matrix(p, q, xp):
        """Eq 4.2.5."""
        phi, theta = q
        m12 = p.m_p * p.l * p.R * xp.cos(theta)
        return [[(p.m_p + p.m_a) * p.R ** 2 + p.m_p * p.l ** 2 * xp.sin(theta) ** 2, m12],
                [m12, p.m_p * p.l ** 2]]

    @staticmethod
    def coriolis_matrix(p, q, qd, xp):
        """Eq 4.2.6."""
        phi, theta = q
        phi_d, theta_d = qd
        sc = p.m_p * p.l ** 2 * xp.sin(theta) * xp.cos(theta)
        return [[sc * theta_d, -p.m_p * p.l * p.R * xp.sin(theta) * theta_d + sc * phi_d],
                [-sc * phi_d, 0]]

    @staticmethod
    def gravity(p, q, xp):
        """Eq 4.2.7."""
        phi, theta = q
        return [[0], [-p.m_p * p.l * p.g * xp.sin(theta)]]

    @staticmethod
    def input_matrix(p, xp):
        """Eq 4.2.8."""
        return [[1], [0]]

    # ---- dimensionless form, Table 4.1 and eqs 4.2.11-4.2.12 -------------
    @staticmethod
    def groups(p, xp):
        """Table 4.1 (rotary pendulum row)."""
        return dict(k1=p.m_a / p.m_p, k2=p.l / p.R, gamma=xp.sqrt(p.l / p.g))

    @staticmethod
    def scaling_terms(p, xp):
        """rho = phi R / l; rows divided by m_p l R and m_p l^2 (section 4.2.2)."""
        gamma2 = p.l / p.g
        return dict(S=[p.R / p.l, 1], q0=[0, 0], s_u=[gamma2 / (p.m_p * p.l * p.R)],
                    E=[1 / (p.m_p * p.l * p.R), 1 / (p.m_p * p.l ** 2)])

    @staticmethod
    def mass_matrix_n(k, q, xp):
        """Eqs 4.2.11-4.2.12 (and 4.3.1)."""
        rho, theta = q
        return [[1 + k.k1 + k.k2 ** 2 * xp.sin(theta) ** 2, xp.cos(theta)], [xp.cos(theta), 1]]

    @staticmethod
    def coriolis_matrix_n(k, q, qd, xp):
        """Eqs 4.2.11-4.2.12, split as eq 4.2.6 splits the dimensional terms."""
        rho, theta = q
        rho_d, theta_d = qd
        sc = k.k2 ** 2 * xp.sin(theta) * xp.cos(theta)
        return [[sc * theta_d, -xp.sin(theta) * theta_d + sc * rho_d], [-sc * rho_d, 0]]

    @staticmethod
    def gravity_n(k, q, xp):
        """Eq 4.2.12: the -sin(theta) term."""
        rho, theta = q
        return [[0], [-xp.sin(theta)]]

    @staticmethod
    def input_matrix_n(k, xp):
        return [[1], [0]]

    # ---- morphed form, eqs 4.3.3-4.3.4 (R -> infinity, k2 -> 0) -----------
    @staticmethod
    def mass_matrix_m(k, q, xp):
        """Eqs 4.3.3-4.3.4."""
        rho, theta = q
        return [[1 + k.k1, xp.cos(theta)], [xp.cos(theta), 1]]

    @staticmethod
    def coriolis_matrix_m(k, q, qd, xp):
        """Eq 4.3.3: the -sin(theta) theta'^2 term."""
        rho, theta = q
        rho_d, theta_d = qd
        return [[0, -xp.sin(theta) * theta_d], [0, 0]]

    @staticmethod
    def gravity_m(k, q, xp):
        """Eq 4.3.4: the -sin(theta) term."""
        rho, theta = q
        return [[0], [-xp.sin(theta)]]

    @staticmethod
    def input_matrix_m(k, xp):
        return [[1], [0]]

    def morphed_group_names(self):
        return ("k1",)

    def morphed_groups(self, family=None):
        self.family(family)
        return types.SimpleNamespace(k1=self.params.m_a / self.params.m_p)

    def target_params(self, family=None):
        self.family(family)
        p = self.params
        return CartPoleParams(m_c=p.m_a, m_p=p.m_p, l=p.l, g=p.g)

    # ---- MuJoCo model -------------------------------------------------------
    def mjcf(self, variant="joint"):
        """The arm on a vertical hinge ``phi``; the pendulum on hinge ``theta`` at its tip.

        The theta hinge's axis is minus the arm's direction, so that theta > 0
        tilts the bob toward increasing phi, as the T of eq 4.2.1 has it.
        """
        self.check_variant(variant)
        p = self.params
        root = mu.new_model(f"{self.name}_{variant}", p.g)
        root.worldbody.add("geom", name="floor", type="plane", size=(2 * p.R + 1, 2 * p.R + 1, 0.1),
                           pos=(0, 0, -0.1), material="grid", contype=0, conaffinity=0)
        arm = root.worldbody.add("body", name="arm")
        phi = arm.add("joint", name="phi", type="hinge", axis=(0, 0, 1))
        mu.point_mass(arm, (p.R, 0, 0), p.m_a, p.R)
        mu.visual(arm, name="arm", type="capsule", fromto=(0, 0, 0, p.R, 0, 0),
                  size=(0.01,), rgba=(0.3, 0.5, 0.8, 1))
        pole = arm.add("body", name="pole", pos=(p.R, 0, 0))
        pole.add("joint", name="theta", type="hinge", axis=(-1, 0, 0))
        mu.point_mass(pole, (0, 0, p.l), p.m_p, p.l)
        mu.visual(pole, name="rod", type="capsule", fromto=(0, 0, 0, 0, 0, p.l),
                  size=(0.01 * p.l + 0.002,), rgba=(0.8, 0.8, 0.8, 1))
        mu.visual(pole, name="bob", type="sphere", pos=(0, 0, p.l), size=(0.08 * p.l,),
                  rgba=(0.8, 0.2, 0.2, 1))
        mu.motor(root, "tau_RP", phi)
        return root
