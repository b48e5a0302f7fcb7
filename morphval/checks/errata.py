"""Printed thesis equations (chapters 3-6) that do not hold, each with its proof.

Every entry carries a ``check`` returning (printed holds, corrected holds),
decided symbolically against ``derivation`` (Lagrange from the stated
kinematics) or against the code's forms, which ``derivation`` verifies in
turn. The suite asserts (False, True) for each entry; the code uses the
corrected forms. Kinds: ``typo`` (a slip of the pen, e.g. a missing
exponent), ``sign``, ``truncation`` (a dropped term), ``error`` (a wrong
statement or model).

The motion equations' entries come from checking every numbered equation of
sections 3.1-3.3, 4.1-4.3, 5.1 and 6.1-6.4 (``tests/ledger``); the control
laws' from implementing them (``controllers``), where each dimensionless law
is checked to be its full law rescaled and each morphed law its limit.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import sympy as sp

from . import derivation as dv
from ..systems import SYSTEMS


@dataclass(frozen=True)
class Erratum:
    equation: str
    printed: str
    correct: str
    kind: str
    note: str
    check: Callable[[], tuple[bool, bool]]
    topic: str = "motion"  # "motion" equations, "control" laws, or "nomenclature"

    def asdict(self):
        return {"equation": self.equation, "printed": self.printed, "correct": self.correct,
                "kind": self.kind, "topic": self.topic, "note": self.note}


def _holds(expr) -> bool:
    return dv.is_zero(expr)


def _proportional(a, b, state) -> bool:
    """True when a = c b with c free of the ``state`` symbols (q, q', q''): then c is
    a/b at any state s0, so a = c b is a b(s0) - a(s0) b = 0 (s0: every angle 0, every
    rate and acceleration 1, where b does not vanish)."""
    s0 = {s: 0 if i < 2 else 1 for i, s in enumerate(state)}
    b0 = b.subs(s0)
    if b0 == 0:
        raise ValueError("the reference row vanishes at the chosen state")
    return _holds(a * b0 - a.subs(s0) * b)


def _newton_euler_ball_arc():
    """Eq 3.2.9 with (3.2.7)-(3.2.8): does it give the ball's Lagrange equation?

    F_f and N are solved from Newton's law in X and Y (3.2.7-3.2.8) with the
    ball centre's acceleration from eqs 3.2.1-3.2.2: the law's matrix in (F_f, N)
    is the rotation by phi - theta, so its inverse is its transpose; the moment
    equation must then be a multiple of the ball row of M q'' + C q' + G = B u.
    """
    d = dv.derive("ball_arc")
    p = SYSTEMS["ball_arc"].Params.symbols()
    theta, phi = d.q
    qdd = sp.symbols("theta_dd phi_dd", real=True)
    centre = sp.Matrix([(p.R + p.R_o) * sp.sin(phi - theta) + (p.R - p.H) * sp.sin(theta),
                        (p.R + p.R_o) * sp.cos(phi - theta) - (p.R - p.H) * sp.cos(theta)])
    vel = centre.jacobian(d.q) * sp.Matrix(d.qd)
    acc = vel.jacobian(d.q) * sp.Matrix(d.qd) + vel.jacobian(d.qd) * sp.Matrix(qdd)
    c, s = sp.cos(phi - theta), sp.sin(phi - theta)
    # (3.2.7)-(3.2.8): [[c, s], [-s, c]] (F_f, N) = (m x'', m y'' + m g)
    Ff = c * p.m * acc[0] - s * (p.m * acc[1] + p.m * p.g)
    theta_BA_dd = qdd[0] - qdd[1] * (p.R + p.R_o) / p.R_o                       # eq 3.2.15
    ball_row = (d.mass_matrix * sp.Matrix(qdd) + d.bias)[1]
    printed = -p.R_o * Ff - p.J_B * theta_BA_dd
    correct = p.R_o * Ff - p.J_B * theta_BA_dd
    state = [*d.q, *d.qd, *qdd]
    return _proportional(printed, ball_row, state), _proportional(correct, ball_row, state)


def _ball_arc_341(entry: str):
    """Eq 3.2.41: the full M divided as section 3.2.3 says (M1 by m R_o^2,
    M2 by m R_o (R + R_o), as the coordinate is (R + R_o) phi / R_o)."""
    d = dv.derive("ball_arc")
    p = SYSTEMS["ball_arc"].Params.symbols()
    phi = d.q[1]
    R, Ro, H, m, J_B = p.R, p.R_o, p.H, p.m, p.J_B
    if entry == "M1":
        def m1(power):
            return (-2 * (R + Ro) * (R - H) / Ro ** power * sp.cos(phi) + p.J_arc / (m * Ro ** 2)
                    + (2 * R ** 2 / Ro ** 2 - 2 * H * R / Ro ** 2 + 2 * R / Ro + 1 + H ** 2 / Ro ** 2)
                    + J_B / (m * Ro ** 2))
        target = d.mass_matrix[0, 0] / (m * Ro ** 2)
        return _holds(m1(1) - target), _holds(m1(2) - target)

    def m2(power):
        return -(-(R - H) / Ro * sp.cos(phi) + R / Ro + 1 + J_B / (m * Ro ** power))
    target = d.mass_matrix[0, 1] / (m * Ro * (R + Ro))
    return _holds(m2(1) - target), _holds(m2(2) - target)


def _ball_arc_334():
    """Eq 3.3.4 row 1: eq 3.2.48's G1 with sin(phi) ~ phi, cos(phi) ~ 1 - phi^2/2."""
    k = SYSTEMS["ball_arc"]().group_symbols()
    theta, phi = sp.symbols("theta phi", real=True)
    g1 = (k.k7 + 1) * sp.sin(phi - theta) + (k.k7 - k.k6 - k.k1 * k.k5) * sp.sin(theta)
    approx = sp.expand_trig(g1).subs({sp.sin(phi): phi, sp.cos(phi): 1 - phi ** 2 / 2})
    printed = (k.k7 + 1) * phi * sp.cos(theta) - (1 + k.k6 + k.k1 * k.k5) * sp.sin(theta)
    correct = printed + (k.k7 + 1) * phi ** 2 / 2 * sp.sin(theta)
    return _holds(printed - approx), _holds(correct - approx)


def _limit_coriolis(name: str, family: str, printed_rows, correct_rows):
    """A printed morphed C against the limit of the dimensionless C q'."""
    system = SYSTEMS[name]()
    parts, q, qd = dv._in_target_coordinates(system, family)
    lim = parts["Cqd"].applyfunc(dv.limit)
    qdv = sp.Matrix(qd)
    printed, correct = printed_rows(q, qd), correct_rows(q, qd)
    return _holds(sp.Matrix(printed) * qdv - lim), _holds(sp.Matrix(correct) * qdv - lim)


def _ball_arc_337():
    """Eq 3.3.7 against the limit R -> oo of eq 3.2.47's C q'."""
    return _limit_coriolis(
        "ball_arc", "fixed",
        lambda q, qd: [[qd[1] * q[1], qd[1] * qd[0]], [-qd[0] * qd[1], 0]],
        lambda q, qd: [[q[1] * qd[1], q[1] * qd[0]], [-qd[0] * q[1], 0]])


def _pendubot_5138():
    """Eq 5.1.38 against the limit L1 -> oo of eq 5.1.30's C q' at q2 = -theta."""
    return _limit_coriolis(
        "pendubot", "tip",
        lambda q, qd: [[0, sp.sin(q[1]) * qd[1]], [0, 0]],
        lambda q, qd: [[0, -sp.sin(q[1]) * qd[1]], [0, 0]])


def _pendubot_5133():
    """Eq 5.1.33's M11 against eq 5.1.29's (which the derivation confirms)."""
    system = SYSTEMS["pendubot"]()
    k = system.group_symbols()
    q2 = sp.Symbol("q2", real=True)
    m11 = system.equations("dimensionless", symbolic=True).mass_matrix([0, q2])[0, 0]
    printed = 2 * k.k2 * sp.cos(q2) + 1 + k.k2 + k.k9 ** 2 * k.k1 + k.k8
    correct = 2 * k.k2 * sp.cos(q2) + 1 + k.k2 ** 2 + k.k9 ** 2 * k.k1 + k.k8
    return _holds(printed - m11), _holds(correct - m11)


def _nomenclature_I1():
    """Reading I1 as the inertia about the shoulder (T = I1 q1'^2 / 2 with no
    m1 Lc1^2 term) against eq 5.1.13's M11, which adds Lc1^2 m1 to I1."""
    system = SYSTEMS["pendubot"]()
    p = system.Params.symbols()
    q2 = sp.Symbol("q2", real=True)
    m11 = system.equations("full", symbolic=True).mass_matrix([0, q2])[0, 0]
    about_shoulder = (2 * p.Lc2 * p.L1 * sp.cos(q2) + p.L1 ** 2 + p.Lc2 ** 2) * p.m2 + p.I1 + p.I2
    centroidal = about_shoulder + p.Lc1 ** 2 * p.m1
    return _holds(about_shoulder - m11), _holds(centroidal - m11)


def _rotary_437():
    """Eq 4.3.7 against eq 4.2.30 at k2 = 0 (whose u1N, eq 4.2.29, vanishes there)."""
    kappa, eps, xi, c, gamma, k1, k2, rho, rho_d, th, th_d = sp.symbols(
        "kappa epsilon xi c gamma k1 k2 rho rho_d theta theta_d", real=True)
    lam = 1 + k1
    B = (1 - sp.cos(th) ** 2 / lam) / xi                                   # eq 4.2.26
    p = (kappa + (xi - 1) / xi) / lam                                      # eq 4.2.25
    u_d = lam * c * (rho_d + p * sp.cos(th) * th_d)                        # eq 4.2.31
    F = sp.sin(th) * sp.cos(th) * rho_d ** 2                                # eq 4.2.28
    den = lam - (kappa + 1) * sp.cos(th) ** 2
    u2 = (lam * kappa * sp.sin(th) * (th_d ** 2 - sp.cos(th)) / den
          + lam * (B * eps * lam ** 2 * rho + B * u_d * gamma - kappa * k2 ** 2 * F * sp.cos(th)) / den)
    limit = u2.subs(k2, 0)
    printed = lam * (kappa * sp.sin(th) * (th_d ** 2 - sp.cos(th) + B * eps * lam ** 2 * rho
                                          + B * u_d * gamma)) / den
    correct = lam * (kappa * sp.sin(th) * (th_d ** 2 - sp.cos(th)) + B * eps * lam ** 2 * rho
                     + B * u_d * gamma) / den
    return _holds(printed - limit), _holds(correct - limit)


def _two_link_6320():
    """Eq 6.3.20's K_1n: -K11 r1 of eq 6.2.16 in the units of tau_N.

    tau_N = gamma^2 u1/(m2 L2 L1) and, with q1~ = (L2/L1) rho~ and d/dt =
    (1/gamma) d/dt_, r1 = q1~' + lambda q1~ = (L2/(L1 gamma)) r1n where
    r1n = rho~' + lambda_n rho~ and lambda_n = gamma lambda.
    """
    K11, r1n, gamma, m2, L1, L2 = sp.symbols("K11 r1n gamma m2 L1 L2", positive=True)
    term = gamma ** 2 / (m2 * L2 * L1) * (-K11 * L2 / (L1 * gamma) * r1n)
    printed = -K11 / (m2 * L1 * L2) * gamma * r1n
    correct = -K11 / (m2 * L1 ** 2) * gamma * r1n
    return _holds(printed - term), _holds(correct - term)


def _two_link_6326():
    """Eq 6.3.26's Psi indices: row 2 of eq 6.2.16, Y_2j (sigma_0j - Psi_j u_2Ld,j)."""
    y3, y6, s3, s6, u3, u6 = sp.symbols("Y23 Y26 sigma03 sigma06 u3 u6", real=True)
    P2, P3, P6 = sp.symbols("Psi2 Psi3 Psi6", positive=True)
    row = y3 * (s3 - P3 * u3) + y6 * (s6 - P6 * u6)
    printed = y3 * (s3 - P2 * u3) + y6 * (s6 - P2 * u6)
    correct = y3 * (s3 - P3 * u3) + y6 * (s6 - P6 * u6)
    return _holds(printed - row), _holds(correct - row)


def _pendubot_rescaling(variant: str):
    """Eqs 5.2.23 / 5.2.25 as printed against the full law 5.2.1 rescaled
    (tau_N = -gamma^2 u/(m2 L2 L1)) at a regular state; the corrected law matches."""
    import numpy as np

    from controllers import pendubot_ida_pbc as ida

    system = SYSTEMS["pendubot"]()
    gains = ida.IdaPbcGains()
    groups = system.dimensionless_groups()
    full = ida.IdaPbcFull(system.params, gains)
    corrected = ida.IdaPbcDimensionless(groups, ida.dimensionless_gains(system.params, gains))
    sc = system.scaling()
    q, qd = np.array([np.pi - 0.4, 0.5]), np.array([0.3, -0.7])
    qn, qnd = sc.state(q, qd)
    want = sc.input(full(0.0, q, qd))[0]
    c, g, k2 = corrected.c, corrected.gains, groups.k2
    if variant == "5.2.23":  # p_2n = -(cos q2 + c3n) rho' + k2 q2'
        p = corrected.momenta(qn, qnd)
        p_printed = np.array([p[0], -(np.cos(qn[1]) + c.c3) * qnd[0] + k2 * qnd[1]])
        printed = -ida.shaped_input(c, g.k, g.varphi_n, g.k_pn, g.k_vn, g.q_d1,
                                    np.pi - k2 * qn[0], qn[1], p_printed, s=k2)
    else:  # k2 lambda_2n grad_2 V_dn in place of lambda_2n grad_2 V_dn
        lam2 = ida.lambdas(c, g.k, g.varphi_n, qn[1])[1]
        dVd2 = ida.grad_Vd(c, g.k, g.k_pn, g.q_d1, np.pi - k2 * qn[0], qn[1])[1]
        printed = corrected(0.0, qn, qnd)[0] + (k2 - 1) * lam2 * dVd2
    close = lambda a: bool(abs(a - want) <= 1e-9 * abs(want))  # noqa: E731
    return close(printed), close(corrected(0.0, qn, qnd)[0])


def _pendubot_5231():
    """Is 5.2.31 the limit of 5.2.25 as L1 grows (tip family)? At a matched state
    the difference must shrink from L1 = 1e4 to 1e5; it grows (like L1^2)."""
    import numpy as np

    from controllers import pendubot_ida_pbc as ida

    base = SYSTEMS["pendubot"]()
    q, qd = np.array([1.0, 0.3]), np.array([0.2, -0.4])      # (rho, q2)
    morphed = ida.IdaPbcMorphed(base.cart_mass_ratio(), ida.IdaPbcGainsN())(0, q * [1, -1], qd * [1, -1])[0]
    diffs, scaled = [], []
    for L1 in (1e4, 1e5):
        grown = base.grow(L1)
        tau = ida.IdaPbcDimensionless(grown.dimensionless_groups(), ida.IdaPbcGainsN())(0, q, qd)[0]
        diffs.append(abs(tau - morphed))
        scaled.append(tau * grown.dimensionless_groups().k2 ** 2)
    printed_holds = bool(diffs[1] < diffs[0])
    # what does hold: k2^2 tau_N tends to a finite limit (the law grows like L1^2)
    correct_holds = bool(abs(scaled[1] - scaled[0]) < 0.05 * abs(scaled[1]) and diffs[1] > 50 * diffs[0])
    return printed_holds, correct_holds


ERRATA: list[Erratum] = [
    Erratum("3.2.9", "-R_o F_f = J_B theta_BA''", "R_o F_f = J_B theta_BA''", "sign",
            "F_f acts along e_t at -R_o e_r from the ball centre, a moment of +R_o F_f. "
            "With the printed sign (3.2.7)-(3.2.9) do not give (3.2.17), nor does adding "
            "(3.2.9) to (3.2.19) give (3.2.20); (3.2.17) and (3.2.20) themselves are right "
            "(Appendix B.1's Maple has R_o Ff - J_b ddA).", _newton_euler_ball_arc),
    Erratum("3.2.41", "M1 = -2 (R+R_o)(R-H)/R_o cos(phi) + ...",
            "M1 = -2 (R+R_o)(R-H)/R_o^2 cos(phi) + ...", "typo",
            "Dividing (3.2.22) by m R_o^2; (3.2.46) has it right.", lambda: _ball_arc_341("M1")),
    Erratum("3.2.41", "M2 = -(-(R-H)/R_o cos(phi) + R/R_o + 1 + J_B/(m R_o))",
            "M2 = -(-(R-H)/R_o cos(phi) + R/R_o + 1 + J_B/(m R_o^2))", "typo",
            "The last term is k4 = J_B/(m R_o^2), as (3.2.46) has it.", lambda: _ball_arc_341("M2")),
    Erratum("3.3.4", "G1 = (k7+1) phi cos(theta) - (1+k6+k1 k5) sin(theta)",
            "G1 = (k7+1) phi cos(theta) - (1+k6+k1 k5) sin(theta) + (k7+1) phi^2/2 sin(theta)",
            "truncation",
            "Substituting sin(phi) ~ phi, cos(phi) ~ 1 - phi^2/2 into (3.2.48) leaves the "
            "phi^2 term, which row 2 keeps; it is rho phi/2 sin(theta) -> 0, so (3.3.8) stands.",
            _ball_arc_334),
    Erratum("3.3.7", "C = [[rho' rho, rho' theta'], [-theta' rho', 0]]",
            "C = [[rho rho', rho theta'], [-rho theta', 0]]", "typo",
            "The limit of (3.3.3) at fixed rho = (k7+1) phi; as printed C q' = "
            "(rho rho' theta' + rho'^2 theta', -rho' theta'^2), not the ball and beam's (3.1.50).",
            _ball_arc_337),
    Erratum("4.3.7", "lambda (kappa sin(theta) (theta'^2 - cos(theta) + B eps lambda^2 rho + B u_d gamma)) / (...)",
            "lambda (kappa sin(theta) (theta'^2 - cos(theta)) + B eps lambda^2 rho + B u_d gamma) / (...)",
            "typo",
            "A misplaced parenthesis: kappa sin(theta) multiplies only (theta'^2 - cos(theta)) in "
            "(4.2.30), whose limit k2 -> 0 this is, and in the cart's (4.1.22) it is said to match.",
            _rotary_437, topic="control"),
    Erratum("5.1.33", "M11 = 2 k2 cos(q2) + 1 + k2 + k9^2 k1 + k8",
            "M11 = 2 k2 cos(q2) + 1 + k2^2 + k9^2 k1 + k8", "typo",
            "It restates (5.1.29), which has k2^2; the limit (5.1.34) is unaffected.",
            _pendubot_5133),
    Erratum("5.1.38", "C = [[0, sin(theta) theta'], [0, 0]]",
            "C = [[0, -sin(theta) theta'], [0, 0]]", "sign",
            "From (5.1.30) with k2 -> 0 the top row is sin(q2) q2'^2 = -sin(theta) theta'^2 at "
            "q2 = -theta (the top row is not negated). As printed (5.1.37)-(5.1.40) do not "
            "reproduce (4.1.11), contrary to the text.", _pendubot_5138),
    Erratum("5.2.23", "p_2n = -(cos(q2) + c_3n) rho' + k2 q2'",
            "p_2n = -(c_2n + c_3n cos(q2)) rho' + k2 q2'", "error",
            "Only this is p = (m2 L1 L2/gamma) p_n of the full momenta; Appendix E.3's code has it. "
            "With the printed form (5.2.25) is not the rescaled (5.2.1), and (5.2.29) follows "
            "from it: truly p_2n -> 0.", lambda: _pendubot_rescaling("5.2.23"), topic="control"),
    Erratum("5.2.25", "... + k2 lambda_2n grad_2 V_dn + ...", "... + lambda_2n grad_2 V_dn + ...",
            "error", "grad V_d scales like grad V; only the p^T M_d^-1 p terms gain k2 "
            "(Appendix E.3's code agrees).", lambda: _pendubot_rescaling("5.2.25"), topic="control"),
    Erratum("5.2.26-5.2.31", "the morphed law tau_N = 2 k k_pn theta + k_vn cos(theta) rho'/(k (k1+1)) "
            "is the limit of (5.2.25)",
            "(5.2.25) grows like L1^2 (lambda_1n ~ 1/k2, not -k as 5.2.30 says; lambda_2n ~ "
            "1/k2^2); 5.2.31 is not its limit", "error",
            "Also the damping term of (5.2.26) has the wrong sign (Delta_dn = -d_2n^2) and "
            "lim V_dn is k_pn q2^2/2, not k_pn q2^2 (5.3.1). The thesis's verdict that the "
            "morphed law fails stands for 5.2.31 as printed.", _pendubot_5231, topic="control"),
    Erratum("6.3.20", "K_1n = K(1,1) sqrt(L2/g) / (m2 L1 L2)",
            "K_1n = K(1,1) sqrt(L2/g) / (m2 L1^2)", "error",
            "Rescaling -K11 r1 by tau_N = gamma^2 u1/(m2 L2 L1) with r1 = (L2/(L1 gamma)) r1n; "
            "the printed form is wrong by k2 = L2/L1, which Appendix F's L1 = L2 = 1 m hides.",
            _two_link_6320, topic="control"),
    Erratum("6.3.26", "(sigma_0)_3 - Psi_2 (u_2Ld)_3, (sigma_0)_6 - Psi_2 (u_2Ld)_6",
            "(sigma_0)_3 - Psi_3 (u_2Ld)_3, (sigma_0)_6 - Psi_6 (u_2Ld)_6", "typo",
            "Each parameter's own bound, as (6.3.25) and (6.3.28) have it.",
            _two_link_6326, topic="control"),
    Erratum("Nomenclature I_1, I_2", "inertia of the link about fixed axis of rotation",
            "centroidal inertia of the link", "error",
            "Eqs 5.1.1 and 6.1.1 add the centre of mass's kinetic energy to I1 q1'^2/2, so "
            "(5.1.13) has Lc1^2 m1 + I1, and Appendix E's I1 = 0.667 = m1 L1^2/12 is a uniform "
            "rod's centroidal inertia.", _nomenclature_I1, topic="nomenclature"),
]
