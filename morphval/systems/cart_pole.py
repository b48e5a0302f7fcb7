"""Inverted pendulum cart (thesis section 4.1, Figure 4.1): the morphing target.

A cart of mass m_c on a horizontal rail carries a pendulum: a massless rod of
length l with a point mass m_p at its end. Coordinates q = (x, theta): x the
cart position, theta the pendulum angle from upright, so that the bob is at
(x + l sin(theta), l cos(theta)) (T and V of eqs 4.1.1-4.1.2). Input: the cart
force tau_IPC. Defaults m_c = 0.44 kg, m_p = 0.14 kg, l = 0.215 m (Appendix C,
the values of [19]).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import mjcf_util as mu
from .base import Framing, Params, System, param


@dataclass(frozen=True)
class CartPoleParams(Params):
    m_c: float = param(0.44, "kg", "mass of the cart", minimum=0)
    m_p: float = param(0.14, "kg", "mass of the pendulum bob", minimum=0)
    l: float = param(0.215, "m", "length of the pendulum", minimum=0)
    g: float = param(9.81, "m/s^2", "acceleration of gravity", minimum=0)


class CartPole(System):
    name = "cart_pole"
    title = "inverted pendulum cart"
    section = "4.1"
    Params = CartPoleParams
    coordinates = ("x", "theta")
    dimensionless_coordinates = ("rho", "theta")
    inputs = ("tau_IPC",)
    state_ranges = ((-2.0, 2.0), (-np.pi, np.pi))
    reference_length = "l"
    reference_mass = "m_p"
    framing = Framing(moving=(("geom", "cart"), ("geom", "bob")), front=("rod", "bob"))
    default_controller = "controlled_lagrangian"
    closed_loop_state = (1.0, 0.3)
    thesis = True

    @staticmethod
    def lagrangian(p, B=((1,), (0,))):
        """Eqs 4.1.1 (T) and 4.1.2 (V): the bob at (x + l sin(theta), l cos(theta));
        the cart force does virtual work on x alone (``B``)."""
        import sympy as sp

        from .lagrange import Lagrangian, coordinates, speed2

        q, qd = coordinates("x", "theta")
        x, theta = q
        bob = [x + p.l * sp.sin(theta), p.l * sp.cos(theta)]
        T = (p.m_c * qd[0] ** 2 + p.m_p * speed2(bob, q, qd)) / 2
        V = p.m_p * p.g * bob[1]
        return Lagrangian(q, qd, T, V, sp.Matrix(B))

    # ---- full form, eqs 4.1.5-4.1.8 --------------------------------------
    @staticmethod
    def mass_matrix(p, q, xp):
        """Eq 4.1.5."""
        x, theta = q
        m12 = p.m_p * p.l * xp.cos(theta)
        return [[p.m_c + p.m_p, m12], [m12, p.m_p * p.l ** 2]]

    @staticmethod
    def coriolis_matrix(p, q, qd, xp):
        """Eq 4.1.6."""
        x, theta = q
        x_d, theta_d = qd
        return [[0, -p.m_p * p.l * xp.sin(theta) * theta_d], [0, 0]]

    @staticmethod
    def gravity(p, q, xp):
        """Eq 4.1.7."""
        x, theta = q
        return [[0], [-p.m_p * p.l * p.g * xp.sin(theta)]]

    @staticmethod
    def input_matrix(p, xp):
        """Eq 4.1.8."""
        return [[1], [0]]

    # ---- dimensionless form, Table 4.1 and eqs 4.1.11-4.1.13 -------------
    @staticmethod
    def groups(p, xp):
        """Table 4.1 (inverted pendulum cart row)."""
        return dict(k1=p.m_c / p.m_p, gamma=xp.sqrt(p.l / p.g))

    @staticmethod
    def scaling_terms(p, xp):
        """rho = x/l; rows divided by m_p l and m_p l^2 (section 4.1.2)."""
        gamma2 = p.l / p.g
        return dict(S=[1 / p.l, 1], q0=[0, 0], s_u=[gamma2 / (p.m_p * p.l)],
                    E=[1 / (p.m_p * p.l), 1 / (p.m_p * p.l ** 2)])

    @staticmethod
    def mass_matrix_n(k, q, xp):
        """Eq 4.1.13."""
        rho, theta = q
        return [[k.k1 + 1, xp.cos(theta)], [xp.cos(theta), 1]]

    @staticmethod
    def coriolis_matrix_n(k, q, qd, xp):
        """Eqs 4.1.11-4.1.12: the -sin(theta) theta'^2 term."""
        rho, theta = q
        rho_d, theta_d = qd
        return [[0, -xp.sin(theta) * theta_d], [0, 0]]

    @staticmethod
    def gravity_n(k, q, xp):
        """Eq 4.1.12: the -sin(theta) term."""
        rho, theta = q
        return [[0], [-xp.sin(theta)]]

    @staticmethod
    def input_matrix_n(k, xp):
        """Eq 4.1.11."""
        return [[1], [0]]

    # ---- MuJoCo model -------------------------------------------------------
    def mjcf(self, variant="joint"):
        """A cart on a slide ``x`` and the pendulum on a hinge ``theta`` at the cart.

        theta turns clockwise in the thesis's figure (bob toward +x for
        theta > 0), so its hinge axis is +y.
        """
        self.check_variant(variant)
        p = self.params
        root = mu.new_model(f"{self.name}_{variant}", p.g)
        root.worldbody.add("geom", name="floor", type="plane", size=(5, 2, 0.1),
                           pos=(0, 0, -0.1), material="grid", contype=0, conaffinity=0)
        mu.visual(root.worldbody, name="rail", type="box", size=(5, 0.01, 0.01),
                  pos=(0, 0, -0.03), rgba=(0.5, 0.5, 0.5, 1))
        cart = root.worldbody.add("body", name="cart")
        x = cart.add("joint", name="x", type="slide", axis=(1, 0, 0))
        mu.point_mass(cart, (0, 0, 0), p.m_c, p.l)
        mu.visual(cart, name="cart", type="box", size=(0.1 * p.l + 0.02, 0.04, 0.02),
                  rgba=(0.3, 0.5, 0.8, 1))
        pole = cart.add("body", name="pole")
        theta = pole.add("joint", name="theta", type="hinge", axis=mu.CW)
        mu.point_mass(pole, (0, 0, p.l), p.m_p, p.l)
        mu.visual(pole, name="rod", type="capsule", fromto=(0, 0, 0, 0, 0, p.l),
                  size=(0.01 * p.l + 0.002,), rgba=(0.8, 0.8, 0.8, 1))
        mu.visual(pole, name="bob", type="sphere", pos=(0, 0, p.l), size=(0.08 * p.l,),
                  rgba=(0.8, 0.2, 0.2, 1))
        self.add_motors(root, x, theta)
        return root

    def add_motors(self, root, x, theta):
        mu.motor(root, "tau_IPC", x)
