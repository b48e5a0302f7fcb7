"""The literature models of sections 3.1.2 and 3.2.2 against MuJoCo's rolling ball.

The thesis claims the often-cited ball-and-beam and ball-and-arc models are
wrong for a real ball. Each model below is the equations of motion that a
paper's assumptions produce, derived here by Lagrange's equation from the
paper's kinematics (as the thesis describes them), and run from the same
initial state as the ``contact`` variant in MuJoCo, where a real sphere rolls
on a real beam or arc by friction and nothing about rolling is written in:

``thesis``   eqs 3.1.22-3.1.25 / 3.2.21-3.2.25 (the reference);
``[12]``     point-mass ball (J_B = R_o = H = 0), eqs 3.1.31-3.1.32;
``[13]``     the mass matrix of eq 3.1.33 (no off-diagonal terms) with the
             thesis's C and G;
``[4]``      the ball's angle r/R_o without the beam's rotation (section
             3.1.1), i.e. theta_B = -r/R_o in the kinetic energy;
``[26]``     ball and arc with a point-mass ball, eqs 3.2.35-3.2.38.

To give [12] and [13] their own geometry, the beam turns about a point in
line with the ball's centre (H = -R_o) with its centre of mass there
(l_beam = 0); the arc turns about its centre of mass (l_arc = 0).
"""
from __future__ import annotations

import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp

from ..systems import lagrange as lg
from ..sim.simulate import simulate
from ..systems import SYSTEMS


def _lambdify(lag: lg.Lagrangian, p):
    """(M(q), h(q, q')) as numpy functions of a parameter object ``p``."""
    names = sorted(s.name for s in (lag.mass_matrix.free_symbols | lag.bias.free_symbols)
                   - set(lag.q) - set(lag.qd))
    args = [sp.Symbol(n, real=True) for n in names]
    sub = {s: a for s in (lag.mass_matrix.free_symbols | lag.bias.free_symbols)
           for a in args if s.name == a.name}
    M = sp.lambdify([lag.q, args], lag.mass_matrix.subs(sub), "numpy")
    h = sp.lambdify([lag.q, lag.qd, args], lag.bias.subs(sub), "numpy")
    values = [getattr(p, n) for n in names]
    return (lambda q: np.array(M(q, values), float),
            lambda q, qd: np.array(h(q, qd, values), float).reshape(-1))


def _ball_beam_model(p, *, ball_angle, point_mass=False, diagonal_mass=False):
    """Lagrange for the ball and beam with a paper's ball-angle kinematics."""
    s = SYSTEMS["ball_beam"].Params.symbols()
    theta, r, thd, rd = sp.symbols("theta r theta_d r_d", real=True)
    q, qd = [theta, r], [thd, rd]
    off = 0 if point_mass else s.R_o + s.H
    centre = [r * sp.cos(theta) - off * sp.sin(theta), r * sp.sin(theta) + off * sp.cos(theta)]
    v2 = lg.speed2(centre, q, qd)
    spin = 0 if point_mass else lg.rate(ball_angle(theta, r, s.R_o), q, qd)
    J_B = 0 if point_mass else s.J_B
    T = (s.J_beam * thd ** 2 + J_B * spin ** 2 + s.m * v2) / 2
    V = s.m * s.g * centre[1] + s.m_B * s.g * s.l_beam * sp.cos(theta)
    lag = lg.Lagrangian(q, qd, T, V, sp.Matrix([[1], [0]]))
    M, h = _lambdify(lag, p)
    if not diagonal_mass:
        return M, h
    # [13]: eq 3.1.33 with the thesis's C q' + G
    return (lambda q: np.diag([p.J_B + p.J_beam + p.m * q[1] ** 2, p.m + p.J_B / p.R_o ** 2])), h


def literature_models(p) -> dict:
    """name -> (M, h) of the ball-and-beam models, at parameters ``p``."""
    true_angle = lambda theta, r, Ro: theta - r / Ro  # noqa: E731  eq 3.1.15
    return {
        "thesis": _ball_beam_model(p, ball_angle=true_angle),
        "[12] point mass": _ball_beam_model(p, ball_angle=true_angle, point_mass=True),
        "[13] eq 3.1.33": _ball_beam_model(p, ball_angle=true_angle, diagonal_mass=True),
        "[4] angle r/R_o": _ball_beam_model(p, ball_angle=lambda theta, r, Ro: -r / Ro),
    }


def _integrate(M, h, q0, qd0, times):
    def rhs(t, y):
        return np.concatenate([y[2:], np.linalg.solve(M(y[:2]), -h(y[:2], y[2:]))])
    sol = solve_ivp(rhs, (times[0], times[-1]), np.concatenate([q0, qd0]), method="DOP853",
                    t_eval=times, rtol=1e-11, atol=1e-12)
    return sol.y[:2].T


def _arc_models(p):
    system = SYSTEMS["ball_arc"](p)
    thesis = system.equations("full")
    R, H, m, J_arc, g = p.R, p.H, p.m, p.J_arc, p.g

    def M26(q):  # eqs 3.2.35-3.2.36
        c = np.cos(q[1])
        m12 = -R * m * (R - (R - H) * c)
        return np.array([[-2 * R * m * (R - H) * c + J_arc + (R ** 2 + (R - H) ** 2) * m, m12],
                         [m12, R ** 2 * m]])

    def h26(q, qd):  # eqs 3.2.37-3.2.38
        theta, phi = q
        a = R * m * (R - H) * np.sin(phi)
        C = np.array([[a * qd[1], -a * (qd[1] - qd[0])], [-a * qd[0], 0.0]])
        G = np.array([g * R * m * np.sin(phi - theta) + g * (R - H) * m * np.sin(theta),
                      -R * g * np.sin(phi - theta) * m])
        return C @ qd + G
    return {"thesis": (thesis.mass_matrix, lambda q, qd: thesis.bias(q, qd)),
            "[26] point mass": (M26, h26)}


def drift_table(duration: float = 1.0) -> list[dict]:
    """Each model's largest coordinate error against MuJoCo's rolling ball, compared
    only while the ball really rolls: the contact run stops where its monitors find
    the ball slipping or leaving the track (``compared_until``, with the cause)."""
    rows = []
    beam = SYSTEMS["ball_beam"]().params
    beam = beam.replace(H=-beam.R_o, l_beam=0.0)
    arc = SYSTEMS["ball_arc"]().params.replace(l_arc=0.0)
    cases = [("ball_beam", beam, literature_models(beam), (0.1, 0.05), (0.0, 0.0)),
             ("ball_arc", arc, _arc_models(arc), (0.1, 0.05), (0.0, 0.0))]
    for name, p, models, q0, qd0 in cases:
        ref = simulate(SYSTEMS[name](p), engine="mujoco", variant="contact", q0=q0, qd0=qd0,
                       duration=duration)
        for label, (M, h) in models.items():
            q = _integrate(M, h, np.array(q0), np.array(qd0), ref.t)
            err = np.abs(q - ref.q)
            rows.append({"system": name, "model": label, "duration": duration,
                         "compared_until": float(ref.t[-1]), "reference_status": ref.status,
                         "reference_cause": ref.cause,
                         "max_error": [float(e) for e in err.max(axis=0)],
                         "final_error": [float(e) for e in err[-1]],
                         "coordinates": list(SYSTEMS[name].coordinates)})
    return rows


def table(rows: list[dict]) -> str:
    """The drift table as text, with how long the ball really rolled."""
    lines = [f"{'system':<11}{'model':<18}{'compared over [s]':>18}  max error (per coordinate)"]
    for r in rows:
        errs = ", ".join(f"{c} {e:.1e}" for c, e in zip(r["coordinates"], r["max_error"]))
        lines.append(f"{r['system']:<11}{r['model']:<18}{r['compared_until']:>18.3f}  {errs}")
    for system in dict.fromkeys(r["system"] for r in rows):
        r = next(r for r in rows if r["system"] == system)
        if r["reference_status"] != "ok":
            lines.append(f"  {system}: compared only while the ball rolls: {r['reference_cause']}")
    return "\n".join(lines)
