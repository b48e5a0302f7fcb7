"""Ball and arc (thesis section 3.2, Figures 3.3-3.4); morphs to the ball and beam.

A ball (m, R_o, J_B) rolls without slip on the outside of a circular arc of
radius R centred at S. The arc turns about a point O a distance H below its
top surface (so S is R - H below O), has inertia J_arc about O and mass m_a
with its centre of mass l_arc above O (V = m_a g l_arc cos(theta), eq 3.2.28).

Coordinates q = (theta, phi): theta the arc angle, counterclockwise; phi the
ball's angle about S measured from the arc's centre line, so that at theta = 0
the ball centre is at x = (R + R_o) sin(phi). In general (eqs 3.2.1-3.2.2)

    x_c = (R + R_o) sin(phi - theta) + (R - H) sin(theta),
    y_c = (R + R_o) cos(phi - theta) - (R - H) cos(theta),

and the ball's absolute rotation is theta_BA = theta - phi (R + R_o)/R_o
(eq 3.2.16). Input: the arc torque tau_BA.

As R grows with everything else fixed (the family ``fixed``: J_arc, m_a, l_arc
held, so that J_arc -> J_beam, m_a -> m_B, l_arc -> l_beam as section 3.3
requires), the dimensionless equations tend to those of the ball and beam with
rho = (R + R_o) phi / R_o. Expanding at fixed rho, phi = rho/(k7 + 1), every
term of M, C q' and G that differs from the limit is O(1/k7) (for instance
M1 - lim M1 = -(1 + k6) rho^2/(k7 + 1) + O(k7^-2) and G2 - sin(theta) =
-rho cos(theta)/(k7 + 1) + O(k7^-2)), so the accelerations converge with
order 1 in R.

Defaults (the thesis gives none): the ball of ``ball_beam`` on a 0.5 m arc with
the beam's mass, inertia and offsets.
"""
from __future__ import annotations

import types
from dataclasses import dataclass

import numpy as np

from . import mjcf_util as mu
from .ball_beam import BallBeam, BallBeamParams, check_ball
from .base import GrowthFamily, ParameterError, Params, System, param


@dataclass(frozen=True)
class BallArcParams(Params):
    m: float = param(0.11, "kg", "mass of the ball", minimum=0)
    R_o: float = param(0.015, "m", "radius of the ball", minimum=0)
    J_B: float = param(1.0e-5, "kg m^2", "centroidal inertia of the ball", minimum=0)
    H: float = param(0.01, "m", "rotation point to arc surface (may be negative)",
                     sample=(-0.01, 0.03))
    R: float = param(0.5, "m", "radius of the arc", minimum=0)
    J_arc: float = param(0.05, "kg m^2", "inertia of the arc about its rotation point", minimum=0)
    m_a: float = param(0.6, "kg", "mass of the arc", minimum=0)
    l_arc: float = param(0.01, "m", "rotation point to the arc's centre of mass (up +)",
                         sample=(-0.02, 0.02))
    g: float = param(9.81, "m/s^2", "acceleration of gravity", minimum=0)

    def check(self):
        check_ball(self)
        if self.J_arc <= self.m_a * self.l_arc ** 2:
            raise ParameterError(
                "J_arc", f"must exceed m_a l_arc^2 = {self.m_a * self.l_arc ** 2:g} kg m^2 "
                f"(parallel-axis theorem), got {self.J_arc:g}")


class BallArc(System):
    name = "ball_arc"
    title = "ball and arc"
    section = "3.2"
    Params = BallArcParams
    coordinates = ("theta", "phi")
    dimensionless_coordinates = ("theta", "rho")
    inputs = ("tau_BA",)
    state_ranges = ((-np.pi, np.pi), (-np.pi / 2, np.pi / 2))
    variants = ("joint", "contact")
    reference_length = "R_o"
    reference_mass = "m"
    framing = BallBeam.framing
    target = BallBeam
    growth_parameter = "R"
    families = (GrowthFamily(
        "fixed", "R grows, everything else held (J_arc -> J_beam, m_a -> m_B, l_arc -> l_beam)",
        expected_order=1, grow=lambda p, R: p.replace(R=R),
        substitution=lambda k, epsilon: {k.k7: 1 / epsilon}),)
    target_signs = (1, 1)
    friction = mu.FRICTION[0]
    #: the contact variant's geom the ball rolls on
    track_geom = "arc"
    rolls = True
    thesis = True

    @staticmethod
    def lagrangian(p):
        """Eqs 3.2.1-3.2.2 (ball centre), 3.2.16 (ball angle), 3.2.26 (T), 3.2.28 (V)."""
        import sympy as sp

        from .lagrange import Lagrangian, coordinates, rate, speed2

        q, qd = coordinates("theta", "phi")
        theta, phi = q
        centre = [(p.R + p.R_o) * sp.sin(phi - theta) + (p.R - p.H) * sp.sin(theta),
                  (p.R + p.R_o) * sp.cos(phi - theta) - (p.R - p.H) * sp.cos(theta)]
        theta_BA = theta - phi * (p.R + p.R_o) / p.R_o
        T = (p.J_arc * qd[0] ** 2 + p.J_B * rate(theta_BA, q, qd) ** 2
             + p.m * speed2(centre, q, qd)) / 2
        V = p.m * p.g * centre[1] + p.m_a * p.g * p.l_arc * sp.cos(theta)
        return Lagrangian(q, qd, T, V, sp.Matrix([[1], [0]]))

    # ---- full form, eqs 3.2.21-3.2.25 ------------------------------------
    @staticmethod
    def mass_matrix(p, q, xp):
        """Eqs 3.2.21-3.2.22."""
        theta, phi = q
        R, Ro, H, m = p.R, p.R_o, p.H, p.m
        m11 = (-2 * m * (R + Ro) * (R - H) * xp.cos(phi) + p.J_arc
               + (2 * R ** 2 - 2 * H * R + 2 * R * Ro + Ro ** 2 + H ** 2) * m + p.J_B)
        m12 = -(R + Ro) * (-m * (R - H) * xp.cos(phi) + m * R + m * Ro + p.J_B / Ro)
        return [[m11, m12], [m12, (R + Ro) ** 2 * (m + p.J_B / Ro ** 2)]]

    @staticmethod
    def coriolis_matrix(p, q, qd, xp):
        """Eq 3.2.23."""
        theta, phi = q
        theta_d, phi_d = qd
        a = (p.R - p.H) * xp.sin(phi) * p.m * (p.R + p.R_o)
        return [[phi_d * a, -a * (phi_d - theta_d)], [-theta_d * a, 0]]

    @staticmethod
    def gravity(p, q, xp):
        """Eq 3.2.24."""
        theta, phi = q
        return [[p.g * (p.R_o + p.R) * p.m * xp.sin(phi - theta)
                 + p.g * ((p.R - p.H) * p.m - p.m_a * p.l_arc) * xp.sin(theta)],
                [-p.m * p.g * (p.R_o + p.R) * xp.sin(phi - theta)]]

    @staticmethod
    def input_matrix(p, xp):
        """Eq 3.2.25."""
        return [[1], [0]]

    # ---- dimensionless form, Table 3.1 and eqs 3.2.45-3.2.49 -------------
    @staticmethod
    def groups(p, xp):
        """Table 3.1 (ball and arc row)."""
        return dict(k1=p.m_a / p.m, k3=p.J_arc / (p.m * p.R_o ** 2),
                    k4=p.J_B / (p.m * p.R_o ** 2), k5=p.l_arc / p.R_o,
                    k6=p.H / p.R_o, k7=p.R / p.R_o, gamma=xp.sqrt(p.R_o / p.g))

    @staticmethod
    def scaling_terms(p, xp):
        """rho = (R + R_o) phi / R_o; rows divided by m R_o^2 and m R_o (R + R_o)."""
        gamma2 = p.R_o / p.g
        return dict(S=[1, (p.R + p.R_o) / p.R_o], q0=[0, 0], s_u=[gamma2 / (p.m * p.R_o ** 2)],
                    E=[1 / (p.m * p.R_o ** 2), 1 / (p.m * p.R_o * (p.R + p.R_o))])

    @staticmethod
    def mass_matrix_n(k, q, xp):
        """Eqs 3.2.45-3.2.46, with phi = rho/(k7 + 1)."""
        theta, rho = q
        phi = rho / (k.k7 + 1)
        m11 = (-2 * (k.k7 - k.k6) * (k.k7 + 1) * xp.cos(phi) + k.k3 + 2 * k.k7 ** 2
               - 2 * k.k7 * k.k6 + 2 * k.k7 + 1 + k.k6 ** 2 + k.k4)
        m12 = -((-k.k7 + k.k6) * xp.cos(phi) + k.k7 + 1 + k.k4)
        return [[m11, m12], [m12, 1 + k.k4]]

    @staticmethod
    def coriolis_matrix_n(k, q, qd, xp):
        """Eq 3.2.47; it multiplies q' = (theta', (k7 + 1) phi') = (theta', rho')."""
        theta, rho = q
        theta_d, rho_d = qd
        phi, phi_d = rho / (k.k7 + 1), rho_d / (k.k7 + 1)
        a = (k.k7 - k.k6) * xp.sin(phi)
        return [[phi_d * a * (k.k7 + 1), -a * (phi_d - theta_d)], [-theta_d * a, 0]]

    @staticmethod
    def gravity_n(k, q, xp):
        """Eq 3.2.48."""
        theta, rho = q
        phi = rho / (k.k7 + 1)
        return [[(k.k7 + 1) * xp.sin(phi - theta) + (k.k7 - k.k6 - k.k1 * k.k5) * xp.sin(theta)],
                [-xp.sin(phi - theta)]]

    @staticmethod
    def input_matrix_n(k, xp):
        """Eq 3.2.49."""
        return [[1], [0]]

    # ---- morphed form, eqs 3.3.6-3.3.9 (R -> infinity) --------------------
    @staticmethod
    def mass_matrix_m(k, q, xp):
        """Eq 3.3.6."""
        theta, rho = q
        m12 = -(k.k6 + 1 + k.k4)
        return [[k.k3 + (1 + k.k6) ** 2 + k.k4 + rho ** 2, m12], [m12, 1 + k.k4]]

    @staticmethod
    def coriolis_matrix_m(k, q, qd, xp):
        """Eq 3.3.7 as corrected (erratum: the printed form has rho' for rho twice)."""
        theta, rho = q
        theta_d, rho_d = qd
        return [[rho_d * rho, rho * theta_d], [-theta_d * rho, 0]]

    @staticmethod
    def gravity_m(k, q, xp):
        """Eq 3.3.8."""
        theta, rho = q
        return [[rho * xp.cos(theta) - (1 + k.k6 + k.k1 * k.k5) * xp.sin(theta)],
                [xp.sin(theta)]]

    @staticmethod
    def input_matrix_m(k, xp):
        """Eq 3.3.9."""
        return [[1], [0]]

    def morphed_group_names(self):
        return ("k1", "k3", "k4", "k5", "k6")

    def morphed_groups(self, family=None):
        self.family(family)
        k = self.groups(self.params, np)
        return types.SimpleNamespace(**{n: k[n] for n in self.morphed_group_names()})

    def target_params(self, family=None):
        self.family(family)
        p = self.params
        return BallBeamParams(m=p.m, R_o=p.R_o, J_B=p.J_B, H=p.H, J_beam=p.J_arc,
                              m_B=p.m_a, l_beam=p.l_arc, g=p.g)

    # ---- MuJoCo model -------------------------------------------------------
    def mjcf(self, variant="joint"):
        """The arc on a hinge at O (the origin) and the ball on it.

        ``joint``: the ball's body hangs from the arc at S with a hinge ``phi``
        about S (clockwise, as phi is) and a ``spin`` hinge at the ball's
        centre tied by spin = -(R/R_o) phi, so that the ball's absolute angle
        theta - phi + spin is eq 3.2.16. ``contact``: the ball is free in the
        plane and rolls on a cylinder of radius R by friction.
        """
        self.check_variant(variant)
        p = self.params
        root = mu.new_model(f"{self.name}_{variant}", p.g)
        s = (0, 0, -(p.R - p.H))
        arc = root.worldbody.add("body", name="arc")
        theta = arc.add("joint", name="theta", type="hinge", axis=mu.CCW)
        mu.rigid_inertia(arc, (0, 0, p.l_arc), p.m_a, p.J_arc - p.m_a * p.l_arc ** 2)
        arc_geom = dict(name="arc", type="cylinder", size=(p.R, 0.03), pos=s,
                        zaxis=(0, 1, 0), rgba=(0.7, 0.6, 0.4, 1))
        mu.motor(root, "tau_BA", theta)
        ball_geom = dict(name="ball", type="sphere", size=(p.R_o,), rgba=(0.8, 0.2, 0.2, 1))
        top = p.R + p.R_o
        if variant == "joint":
            mu.visual(arc, **arc_geom)
            ball = arc.add("body", name="ball", pos=s)
            phi = ball.add("joint", name="phi", type="hinge", axis=mu.CW)
            spin = ball.add("joint", name="spin", type="hinge", axis=mu.CCW, pos=(0, 0, top))
            mu.tie(root, spin, phi, -p.R / p.R_o)
            mu.visual(ball, pos=(0, 0, top), **ball_geom)
            mu.rigid_inertia(ball, (0, 0, top), p.m, p.J_B)
        else:
            mu.contact_options(root)
            mu.contact_geom(arc, **arc_geom)
            ball = root.worldbody.add("body", name="ball", pos=(0, 0, p.H + p.R_o))
            ball.add("joint", name="ball_x", type="slide", axis=(1, 0, 0))
            ball.add("joint", name="ball_z", type="slide", axis=(0, 0, 1))
            ball.add("joint", name="ball_spin", type="hinge", axis=mu.CCW)
            mu.contact_geom(ball, **ball_geom)
            mu.rigid_inertia(ball, (0, 0, 0), p.m, p.J_B)
        return root

    # ---- the contact variant's state in the thesis's coordinates -----------
    def contact_state(self, model, data):
        """(theta, phi) and rates from the free ball: phi - theta is the angle of
        the ball centre about S from the arc's centre line (eqs 3.2.1-3.2.2)."""
        p = self.params
        theta, theta_d = data.joint("theta").qpos[0], data.joint("theta").qvel[0]
        X, Y = data.joint("ball_x").qpos[0], p.H + p.R_o + data.joint("ball_z").qpos[0]
        Xd, Yd = data.joint("ball_x").qvel[0], data.joint("ball_z").qvel[0]
        b = p.R - p.H
        dx, dy = X - b * np.sin(theta), Y + b * np.cos(theta)
        dxd, dyd = Xd - b * np.cos(theta) * theta_d, Yd - b * np.sin(theta) * theta_d
        psi_d = (dxd * dy - dx * dyd) / (dx ** 2 + dy ** 2)
        return (np.array([theta, theta + np.arctan2(dx, dy)]),
                np.array([theta_d, theta_d + psi_d]))

    def contact_set_state(self, model, data, q, qd):
        """Place the free ball at (theta, phi), rolling: eqs 3.2.1-3.2.4 and 3.2.14-3.2.16."""
        p = self.params
        (theta, phi), (theta_d, phi_d) = q, qd
        a, b = p.R + p.R_o, p.R - p.H
        data.joint("theta").qpos[0], data.joint("theta").qvel[0] = theta, theta_d
        data.joint("ball_x").qpos[0] = a * np.sin(phi - theta) + b * np.sin(theta)
        data.joint("ball_z").qpos[0] = a * np.cos(phi - theta) - b * np.cos(theta) - p.H - p.R_o
        data.joint("ball_x").qvel[0] = (a * np.cos(phi - theta) * (phi_d - theta_d)
                                        + b * np.cos(theta) * theta_d)
        data.joint("ball_z").qvel[0] = (-a * np.sin(phi - theta) * (phi_d - theta_d)
                                        + b * np.sin(theta) * theta_d)
        data.joint("ball_spin").qpos[0] = self.ball_angle(q)
        data.joint("ball_spin").qvel[0] = theta_d - phi_d * a / p.R_o

    def ball_angle(self, q):
        """The ball's absolute rotation theta_BA = theta - phi (R + R_o)/R_o (eq 3.2.16)."""
        return q[0] - q[1] * (self.params.R + self.params.R_o) / self.params.R_o

    # ---- what rolling needs (the validity monitors of ``sim.monitors``) -----
    def ball_centre(self, q):
        """(x_c, y_c) of eqs 3.2.1-3.2.2."""
        theta, phi = q
        a, b = self.params.R + self.params.R_o, self.params.R - self.params.H
        return np.array([a * np.sin(phi - theta) + b * np.sin(theta),
                         a * np.cos(phi - theta) - b * np.cos(theta)])

    def contact_normal(self, q):
        """The arc's outward normal at the contact: from S toward the ball centre."""
        return np.array([np.sin(q[1] - q[0]), np.cos(q[1] - q[0])])

    def on_track(self, q) -> bool:
        """The arc is a whole cylinder: the ball can only leave it by losing contact."""
        return True

