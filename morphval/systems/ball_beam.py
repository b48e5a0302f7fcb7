"""Ball and beam with offset (thesis section 3.1, Figures 3.1-3.2).

A ball of mass m, radius R_o and centroidal inertia J_B rolls without slip on
a beam whose surface lies a distance H above the beam's rotation point; the
beam has inertia J_beam about that point and mass m_B with its centre of mass
l_beam above it (V = m_B g l_beam cos(theta), eq 3.1.28).

Coordinates q = (theta, r): theta the beam angle, counterclockwise; r the
ball centre's position along the beam from the beam's longitudinal midpoint,
so the ball centre is at (eqs 3.1.5-3.1.6)

    x_c = r cos(theta) - (R_o + H) sin(theta),
    y_c = r sin(theta) + (R_o + H) cos(theta),

and the ball's absolute rotation is theta_B = theta - r/R_o (eq 3.1.15).
Input: the beam torque tau_BB.

The thesis gives no numbers for this system; the defaults are a 30 mm solid
steel ball (m = 0.11 kg, J_B = 2/5 m R_o^2) on a 1 m, 0.6 kg beam
(J_beam = m_B L^2/12 = 0.05 kg m^2) whose surface is 10 mm above the pivot
and whose centre of mass is 10 mm above it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import mjcf_util as mu
from .base import Framing, ParameterError, Params, System, param


@dataclass(frozen=True)
class BallBeamParams(Params):
    m: float = param(0.11, "kg", "mass of the ball", minimum=0)
    R_o: float = param(0.015, "m", "radius of the ball", minimum=0)
    J_B: float = param(1.0e-5, "kg m^2", "centroidal inertia of the ball", minimum=0)
    H: float = param(0.01, "m", "rotation point to beam surface (may be negative)",
                     sample=(-0.01, 0.03))
    J_beam: float = param(0.05, "kg m^2", "inertia of the beam about its rotation point", minimum=0)
    m_B: float = param(0.6, "kg", "mass of the beam", minimum=0)
    l_beam: float = param(0.01, "m", "rotation point to the beam's centre of mass (up +)",
                          sample=(-0.02, 0.02))
    g: float = param(9.81, "m/s^2", "acceleration of gravity", minimum=0)

    def check(self):
        check_ball(self)
        if self.J_beam <= self.m_B * self.l_beam ** 2:
            raise ParameterError(
                "J_beam", f"must exceed m_B l_beam^2 = {self.m_B * self.l_beam ** 2:g} kg m^2 "
                f"(parallel-axis theorem), got {self.J_beam:g}")


def check_ball(p) -> None:
    """A ball's centroidal inertia is at most that of a thin shell, 2/3 m R_o^2."""
    shell = 2.0 / 3.0 * p.m * p.R_o ** 2
    if p.J_B > shell:
        raise ParameterError("J_B", f"must be in (0, 2/3 m R_o^2 = {shell:g}] kg m^2, got {p.J_B:g}")


class BallBeam(System):
    name = "ball_beam"
    title = "ball and beam"
    section = "3.1"
    Params = BallBeamParams
    coordinates = ("theta", "r")
    dimensionless_coordinates = ("theta", "rho")
    inputs = ("tau_BB",)
    state_ranges = ((-np.pi, np.pi), (-0.5, 0.5))
    variants = ("joint", "contact")
    #: half the beam's length [m] (the model's box), and the friction coefficient the
    #: rolling model assumes (the contact variant's)
    track_half_length = 0.5
    friction = mu.FRICTION[0]
    #: the contact variant's geom the ball rolls on
    track_geom = "beam"
    rolls = True
    thesis = True
    reference_length = "R_o"
    reference_mass = "m"
    framing = Framing(moving=(("geom", "ball"),), anchors=((0.0, 0.0, 0.0),),
                      min_half=5.0, max_half=20.0)

    @staticmethod
    def lagrangian(p):
        """Eqs 3.1.5-3.1.6 (ball centre), 3.1.15 (ball angle), 3.1.26 (T), 3.1.28 (V)."""
        import sympy as sp

        from .lagrange import Lagrangian, coordinates, rate, speed2

        q, qd = coordinates("theta", "r")
        theta, r = q
        centre = [r * sp.cos(theta) - (p.R_o + p.H) * sp.sin(theta),
                  r * sp.sin(theta) + (p.R_o + p.H) * sp.cos(theta)]
        theta_B = theta - r / p.R_o
        T = (p.J_beam * qd[0] ** 2 + p.J_B * rate(theta_B, q, qd) ** 2
             + p.m * speed2(centre, q, qd)) / 2
        V = p.m * p.g * centre[1] + p.m_B * p.g * p.l_beam * sp.cos(theta)
        return Lagrangian(q, qd, T, V, sp.Matrix([[1], [0]]))

    # ---- full form, eqs 3.1.22-3.1.25 ------------------------------------
    @staticmethod
    def mass_matrix(p, q, xp):
        """Eq 3.1.22."""
        theta, r = q
        m12 = -(p.H + p.R_o) * p.m - p.J_B / p.R_o
        return [[(p.R_o + p.H) ** 2 * p.m + p.J_B + p.J_beam + p.m * r ** 2, m12],
                [m12, p.m + p.J_B / p.R_o ** 2]]

    @staticmethod
    def coriolis_matrix(p, q, qd, xp):
        """Eq 3.1.23."""
        theta, r = q
        theta_d, r_d = qd
        return [[p.m * r * r_d, p.m * r * theta_d],
                [-p.m * r * theta_d, 0]]

    @staticmethod
    def gravity(p, q, xp):
        """Eq 3.1.24."""
        theta, r = q
        return [[-(p.R_o + p.H) * p.m * p.g * xp.sin(theta) + r * p.m * p.g * xp.cos(theta)
                 - p.g * p.m_B * p.l_beam * xp.sin(theta)],
                [p.m * p.g * xp.sin(theta)]]

    @staticmethod
    def input_matrix(p, xp):
        """Eq 3.1.25: the torque acts on theta only."""
        return [[1], [0]]

    # ---- dimensionless form, Table 3.1 and eqs 3.1.49-3.1.52 -------------
    @staticmethod
    def groups(p, xp):
        """Table 3.1 (ball and beam row)."""
        return dict(k1=p.m_B / p.m, k3=p.J_beam / (p.m * p.R_o ** 2),
                    k4=p.J_B / (p.m * p.R_o ** 2), k5=p.l_beam / p.R_o,
                    k6=p.H / p.R_o, gamma=xp.sqrt(p.R_o / p.g))

    @staticmethod
    def scaling_terms(p, xp):
        """rho = r/R_o; rows divided by m R_o^2 and m R_o (section 3.1.3)."""
        gamma2 = p.R_o / p.g
        return dict(S=[1, 1 / p.R_o], q0=[0, 0], s_u=[gamma2 / (p.m * p.R_o ** 2)],
                    E=[1 / (p.m * p.R_o ** 2), 1 / (p.m * p.R_o)])

    @staticmethod
    def mass_matrix_n(k, q, xp):
        """Eq 3.1.49."""
        theta, rho = q
        m12 = -k.k4 - 1 - k.k6
        return [[k.k4 + (1 + k.k6) ** 2 + rho ** 2 + k.k3, m12], [m12, k.k4 + 1]]

    @staticmethod
    def coriolis_matrix_n(k, q, qd, xp):
        """Eq 3.1.50."""
        theta, rho = q
        theta_d, rho_d = qd
        return [[rho * rho_d, rho * theta_d], [-rho * theta_d, 0]]

    @staticmethod
    def gravity_n(k, q, xp):
        """Eq 3.1.51."""
        theta, rho = q
        return [[rho * xp.cos(theta) - (1 + k.k6 + k.k1 * k.k5) * xp.sin(theta)],
                [xp.sin(theta)]]

    @staticmethod
    def input_matrix_n(k, xp):
        """Eq 3.1.52."""
        return [[1], [0]]

    # ---- MuJoCo model -------------------------------------------------------
    def mjcf(self, variant="joint"):
        """The beam on a hinge at the origin and the ball on it.

        ``joint``: the ball rides a slide joint ``r`` along the beam at height
        R_o + H, with a ``spin`` hinge tied to it by spin = -r/R_o (eq 3.1.15,
        relative to the beam). ``contact``: the ball is free in the plane
        (``ball_x``, ``ball_z``, ``ball_spin``) and rolls on a box by friction.
        """
        self.check_variant(variant)
        p = self.params
        root = mu.new_model(f"{self.name}_{variant}", p.g)
        half_len, half_thick = self.track_half_length, 0.005
        root.worldbody.add("geom", name="floor", type="plane", size=(2, 2, 0.1),
                           pos=(0, 0, -0.3), material="grid", contype=0, conaffinity=0)
        beam = root.worldbody.add("body", name="beam")
        theta = beam.add("joint", name="theta", type="hinge", axis=mu.CCW)
        mu.rigid_inertia(beam, (0, 0, p.l_beam), p.m_B, p.J_beam - p.m_B * p.l_beam ** 2)
        beam_geom = dict(name="beam", type="box", size=(half_len, 0.03, half_thick),
                         pos=(0, 0, p.H - half_thick), rgba=(0.7, 0.6, 0.4, 1))
        mu.motor(root, "tau_BB", theta)
        ball_geom = dict(name="ball", type="sphere", size=(p.R_o,), rgba=(0.8, 0.2, 0.2, 1))
        if variant == "joint":
            mu.visual(beam, **beam_geom)
            ball = beam.add("body", name="ball", pos=(0, 0, p.R_o + p.H))
            r = ball.add("joint", name="r", type="slide", axis=(1, 0, 0))
            spin = ball.add("joint", name="spin", type="hinge", axis=mu.CCW)
            mu.tie(root, spin, r, -1.0 / p.R_o)
            mu.visual(ball, **ball_geom)
        else:
            mu.contact_options(root)
            mu.contact_geom(beam, **beam_geom)
            ball = root.worldbody.add("body", name="ball", pos=(0, 0, p.R_o + p.H))
            ball.add("joint", name="ball_x", type="slide", axis=(1, 0, 0))
            ball.add("joint", name="ball_z", type="slide", axis=(0, 0, 1))
            ball.add("joint", name="ball_spin", type="hinge", axis=mu.CCW)
            mu.contact_geom(ball, **ball_geom)
        mu.rigid_inertia(ball, (0, 0, 0), p.m, p.J_B)
        return root

    # ---- the contact variant's state in the thesis's coordinates -----------
    def contact_state(self, model, data):
        """(theta, r) and rates from the free ball: r = X cos(theta) + Y sin(theta) (eqs 3.1.5-3.1.6)."""
        p = self.params
        theta, theta_d = data.joint("theta").qpos[0], data.joint("theta").qvel[0]
        X, Y = data.joint("ball_x").qpos[0], p.R_o + p.H + data.joint("ball_z").qpos[0]
        Xd, Yd = data.joint("ball_x").qvel[0], data.joint("ball_z").qvel[0]
        c, s = np.cos(theta), np.sin(theta)
        r = X * c + Y * s
        r_d = Xd * c + Yd * s + theta_d * (-X * s + Y * c)
        return np.array([theta, r]), np.array([theta_d, r_d])

    def contact_set_state(self, model, data, q, qd):
        """Place the free ball at (theta, r), rolling: eqs 3.1.5-3.1.8 and 3.1.15-3.1.16."""
        p = self.params
        (theta, r), (theta_d, r_d) = q, qd
        c, s, a = np.cos(theta), np.sin(theta), p.R_o + p.H
        data.joint("theta").qpos[0], data.joint("theta").qvel[0] = theta, theta_d
        data.joint("ball_x").qpos[0] = r * c - a * s
        data.joint("ball_z").qpos[0] = r * s + a * c - a
        data.joint("ball_x").qvel[0] = r_d * c - r * s * theta_d - a * c * theta_d
        data.joint("ball_z").qvel[0] = r_d * s + r * c * theta_d - a * s * theta_d
        data.joint("ball_spin").qpos[0] = theta - r / p.R_o
        data.joint("ball_spin").qvel[0] = theta_d - r_d / p.R_o

    def ball_angle(self, q):
        """The ball's absolute rotation theta_B = theta - r/R_o (eq 3.1.15)."""
        return q[0] - q[1] / self.params.R_o

    # ---- what rolling needs (the validity monitors of ``sim.monitors``) -----
    def ball_centre(self, q):
        """(x_c, y_c) of eqs 3.1.5-3.1.6."""
        theta, r = q
        a = self.params.R_o + self.params.H
        return np.array([r * np.cos(theta) - a * np.sin(theta), r * np.sin(theta) + a * np.cos(theta)])

    def contact_normal(self, q):
        """The beam surface's outward normal (-sin theta, cos theta)."""
        return np.array([-np.sin(q[0]), np.cos(q[0])])

    def on_track(self, q) -> bool:
        """The ball's contact point lies on the beam (|r| within its half length)."""
        return abs(q[1]) <= self.track_half_length

