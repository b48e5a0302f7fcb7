"""Sufficient conditions for an energy-based law to morph (thesis section 7.2).

Section 7.2 proposes two: (C1) the desired mass matrix M_d morphs to one that
is positive definite; (C2) the desired potential V_d morphs to one that is
positive definite near the equilibrium. ``conditions`` measures both along the
growth parameter P for the two energy-based laws, with the dimensionless gains
held at the base system's (``pair.held_laws``, as the studies do), and sets
them against the closed loop at every value: the growth study's verdict
(``study.run_point``'s ``stabilized``) and the local one (the spectral
abscissa of the linearized dimensionless closed loop at the equilibrium). A
matrix counts as positive definite when its smallest eigenvalue exceeds
``PD_TOLERANCE`` times its largest magnitude (a semidefinite limit is not
definite).

**Controlled Lagrangian, rotary pendulum -> cart-pole** (eqs 4.1.14-4.1.17,
4.2.13-4.2.31, 4.3.5-4.3.8). The law shapes the metric [[lambda, beta cos],
[beta cos, alpha]] (the cart-pole's, and the rotary pendulum's once u1 of eq
4.2.14 has cancelled the arm's alpha sin^2 inertia) as in [19]: T_c =
T(s' + tau theta') + sigma/2 lambda tau^2 theta'^2 + (rho-1)/2 lambda
(s' + beta cos theta'/lambda + tau theta')^2 with tau = kappa beta cos/lambda.
With c = eps = 0 the closed loop conserves its energy for sigma = -1/kappa at
any rho (the kinetic matching), and u_d (eq 4.1.15) makes that energy's rate
exactly c lambda (s' + p cos theta')^2 only at rho = xi, which is where xi
enters p and B (eqs 4.1.16-4.1.17). So M_c = [[xi lambda, xi (kappa+1) beta
cos], [., alpha + (kappa+1)(xi (kappa+1) - 1) beta^2 cos^2/lambda]]: for xi < 0
and kappa + 1 > alpha lambda/beta^2 (the thesis's gains) negative definite at
the upright, where the controlled energy has its maximum and rises under u_d.
The Lyapunov function is its negative: M_d = -M_c, with det M_d = xi lambda
(alpha - beta^2 (kappa+1) cos^2/lambda), positive exactly where eq 4.1.14's
denominator is negative, |theta| < arccos sqrt(alpha lambda/(beta^2 (kappa+1))).
The potential matching (eq 2.11) for this M_d makes the shaped part of V_d a
function of s + p sin(theta), so

    V_d = -D (1 - cos theta) - eps D lambda^2/(2 beta^2) (s + p sin theta)^2;

the law's potential term B eps D lambda^2 s/beta^2 is that one without the
p sin(theta) (an O(eps) term the law omits). In the dimensionless form
(alpha = beta = 1, lambda = 1 + k1, D = -1) neither contains k2 = l/R: M_d and
V_d do not change as R grows and are their own limit, the cart-pole's (4.1.22)
at kappa = 25; at finite R the closed loop is that controlled Lagrangian up to
O(k2^2) (u1 and F_alpha, eqs 4.2.14, 4.2.16).

**IDA-PBC, pendubot -> cart-pole** (eqs 5.2.1-5.2.25): M_dn of eq 5.2.13
(``desired_mass_matrix_n``), V_dn = c5n/k (cos(q1 + q2) + 1) + k_pn/2 (q2 +
2 q1 - (pi + q_d1))^2 (eqs 5.2.3, 5.2.16-5.2.17), both in (q1, q2) at (pi, 0).
The Hessian [[a + 4 k_pn, a + 2 k_pn], [a + 2 k_pn, a + k_pn]], a = c5n/k =
k2/k, has determinant a k_pn: positive at every L1 but tending to 0, so its
limit k_pn [[4, 2], [2, 1]] is only semidefinite (eq 5.3.1's k_pn q2^2 is flat
along the cart); M_dn's limit is eq 5.3.2, indefinite. The limits are taken
symbolically (sympy, epsilon = L2/L1 -> 0 under the growth family,
``System.growth_substitution``).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import sympy as sp
from scipy.optimize import brentq

from ..checks import morph
from ..errors import choice, jsonable, real
from ..systems import SYSTEMS, lookup
from . import pair
from . import study as ST

#: an eigenvalue at most this times the largest magnitude counts as zero
PD_TOLERANCE = 1e-9
#: angles sampled (on [0, pi]) before refining the edge of M_d's positive-definite interval
ANGLE_GRID = 361
#: growth values sampled for the interval of P where M_d is positive definite, over
#: SCAN_DECADES below the first value to SCAN_DECADES above the last
P_GRID, SCAN_DECADES = 241, 2.0


# ---- the laws that shape energy -----------------------------------------------------
def energy_law(name: str, family: str | None = None):
    """The default law of the system called ``name`` in its dimensionless form, at its
    base parameters (its gains are the held ones), if it shapes energy
    (``Controller.energy_shaping``), else None."""
    cls = lookup(name)
    if cls.target is None or cls.default_controller is None:
        return None
    base = cls()
    law = pair.held_laws(None, base, base, base.family(family))[0]
    return law if law.energy_shaping is not None else None


def systems() -> list[str]:
    """The systems that morph under a default law that shapes energy: those the study
    covers (the rotary pendulum's controlled Lagrangian, the pendubot's IDA-PBC)."""
    return [name for name in SYSTEMS if energy_law(name) is not None]


# ---- measurements ------------------------------------------------------------------
def positive_definite(matrix) -> bool:
    """Smallest eigenvalue above PD_TOLERANCE times the largest magnitude."""
    eig = np.linalg.eigvalsh(np.asarray(matrix, float))
    return bool(eig[0] > PD_TOLERANCE * np.max(np.abs(eig)))


def potential_hessian(expr_of_q, equilibrium) -> np.ndarray:
    """The Hessian of the sympy V_d(q) at ``equilibrium``."""
    q = sp.symbols("q_a q_b", real=True)
    H = sp.hessian(expr_of_q(q), q).subs(dict(zip(q, equilibrium)))
    return np.array(H.evalf(), float)


def pd_half_width(mass_at) -> float:
    """The half-width [rad] of the angle interval around 0 where ``mass_at(angle)`` is
    positive definite (0 if it is not at 0, pi if everywhere on [0, pi])."""
    grid = np.linspace(0.0, math.pi, ANGLE_GRID)
    pd = [positive_definite(mass_at(a)) for a in grid]
    if not pd[0]:
        return 0.0
    if all(pd):
        return math.pi
    i = pd.index(False)
    return float(brentq(lambda a: np.linalg.eigvalsh(mass_at(a))[0], grid[i - 1], grid[i],
                        xtol=1e-12))


def spectral_abscissa(original, law) -> float:
    """max Re eig of the dimensionless closed loop's Jacobian at the equilibrium (central
    differences of the equations of motion under ``law``, ``pair.closed_loop_jacobian``)."""
    J = pair.closed_loop_jacobian(original, "dimensionless", law)
    return float(np.max(np.linalg.eigvals(J).real))


def _gap(matrix, limit) -> float:
    """Relative Frobenius distance of ``matrix`` from ``limit``."""
    return float(np.linalg.norm(np.asarray(matrix) - limit) / np.linalg.norm(limit))


def symbolic_limits(name: str, family: str) -> dict:
    """M_d and the Hessian of V_d as epsilon ~ 1/P -> 0, by sympy (in the groups, then at
    the base system's k1); an eigenvalue within PD_TOLERANCE of zero is reported as 0."""
    base, law = lookup(name)(), energy_law(name, family)
    eps = sp.Symbol("epsilon", positive=True)
    Md, Vd, numbers = law.symbolic_shaping(base, family, eps)
    q = sp.symbols("q_a q_b", real=True)
    H = sp.hessian(Vd(q), q).subs(dict(zip(q, law.energy_shaping.equilibrium)))
    out = {}
    for key, M in (("M_d", Md), ("V_d_hessian", H)):
        lim = M.applyfunc(lambda x: sp.limit(x, eps, 0))
        value = np.array(lim.subs(numbers).evalf(), float)
        eig = np.linalg.eigvalsh(value)
        eig[np.abs(eig) <= PD_TOLERANCE * np.max(np.abs(eig))] = 0.0  # rounding of a zero
        out[key] = {"matrix": value.tolist(), "symbolic": str(lim.evalf(5).tolist()),
                    "eigenvalues": eig.tolist(), "determinant": float(np.prod(eig)),
                    "positive_definite": positive_definite(value)}
    return out


def _at(base, name, family, value, spec: ST.StudySpec, limits) -> dict:
    """One growth value: both conditions, the study's verdict and the local one."""
    original = base.grow(value, family)
    law = pair.held_laws(None, base, original, family)[0]
    Md = law.desired_mass(0.0)
    H = potential_hessian(law.desired_potential, law.energy_shaping.equilibrium)
    abscissa = spectral_abscissa(original, law)
    return {"value": float(value), "M_d": Md.tolist(),
            "M_d_eigenvalues": np.linalg.eigvalsh(Md).tolist(), "M_d_pd": positive_definite(Md),
            "M_d_pd_half_width": pd_half_width(law.desired_mass),
            "M_d_limit_gap": _gap(Md, limits["M_d"]["matrix"]),
            "V_d_hessian": H.tolist(), "V_d_hessian_eigenvalues": np.linalg.eigvalsh(H).tolist(),
            "V_d_pd": positive_definite(H),
            "V_d_limit_gap": _gap(H, limits["V_d_hessian"]["matrix"]),
            "stabilized": bool(ST.run_point(spec, value)["stabilized"]),
            "spectral_abscissa": abscissa, "locally_stable": abscissa < 0}


def _valid(base, family, value) -> bool:
    try:
        base.grow(value, family)
    except ValueError:
        return False
    return True


def _domain_edge(base, family, bad: float, good: float) -> float:
    """The smallest growth value the family reaches, between ``bad`` and ``good``, by
    bisection to 1e-9 relative (the reachable end)."""
    while good - bad > 1e-9 * good:
        mid = 0.5 * (bad + good)
        bad, good = (bad, mid) if _valid(base, family, mid) else (mid, good)
    return good


def pd_interval(name: str, family: str, lo: float, hi: float) -> dict:
    """Where M_d is positive definite at the equilibrium, P scanned log-uniformly on
    [lo, hi] (P_GRID values; growth values the family cannot reach skipped), each
    change refined by bisection: ``intervals`` [[from, to], ...] and what ends each
    (``"root"``, ``"domain"``: the family's smallest value, or ``"scan"``)."""
    base = lookup(name)()

    def smallest(value):
        law = pair.held_laws(None, base, base.grow(value, family), family)[0]
        eig = np.linalg.eigvalsh(law.desired_mass(0.0))
        return eig[0] - PD_TOLERANCE * np.max(np.abs(eig))

    grid = list(np.geomspace(lo, hi, P_GRID))
    start = [_valid(base, family, v) for v in grid].index(True)
    edge = start > 0
    if edge:
        grid = [_domain_edge(base, family, grid[start - 1], grid[start])] + grid[start:]
    pd = [smallest(v) > 0 for v in grid]
    cuts = [i for i in range(1, len(grid)) if pd[i] != pd[i - 1]]
    bounds = ([(grid[0], "domain" if edge else "scan")]
              + [(float(brentq(smallest, grid[i - 1], grid[i], xtol=1e-12 * grid[i])), "root")
                 for i in cuts] + [(grid[-1], "scan")])
    held = [k for k, i in enumerate([0] + cuts) if pd[i]]
    return {"intervals": [[float(bounds[k][0]), float(bounds[k + 1][0])] for k in held],
            "ends": [[bounds[k][1], bounds[k + 1][1]] for k in held],
            "scanned": [float(grid[0]), float(hi)]}


def conditions(system_name: str, *, family: str | None = None, values=None,
               closed_horizon: float | None = None) -> dict:
    """C1 and C2 of section 7.2 along the growth of ``system_name`` (``rotary_pendulum``:
    the controlled Lagrangian, growth R; ``pendubot``: IDA-PBC, growth L1), against the
    closed loop; the JSON document (no NaN) of the module docstring's measurements.

    ``values``: growth values [m] (default ``morph.default_values``); ``closed_horizon``:
    the study's closed-loop horizon in t/gamma (default: the system's)."""
    if not isinstance(system_name, str) or system_name not in systems():
        choice("system_name", system_name, systems())
    cls = lookup(system_name)
    base = cls()
    family = base.family(None if family is None else choice("family", family, cls.family_names()))
    values = ST.check_values("values", values if values is not None
                             else morph.default_values(base), base, family)
    horizon = (cls.closed_loop_horizon if closed_horizon is None
               else real("closed_horizon", closed_horizon, lo=0.0, lo_open=True))
    q0, qd0 = ST.default_state(system_name)
    spec = ST.StudySpec(system_name, family, tuple(values), q0, qd0, closed_horizon=horizon)
    limits = symbolic_limits(system_name, family)
    points = [_at(base, system_name, family, v, spec, limits) for v in values]
    law = energy_law(system_name, family)
    doc = {"system": system_name, "law": law.name, "target": cls.target.name,
           "parameter": cls.growth_parameter, "parameter_unit": "m", "family": family,
           "coordinates": list(law.energy_shaping.coordinates),
           "equilibrium": list(law.energy_shaping.equilibrium), "angle": law.energy_shaping.angle,
           "gains": dataclasses.asdict(law.gains),
           "closed_horizon": horizon, "points": points, "limit": limits,
           "pd_interval": pd_interval(system_name, family, values[0] / 10 ** SCAN_DECADES,
                                      values[-1] * 10 ** SCAN_DECADES),
           "agreement": agreement(points)}
    doc["verdict"] = verdict(doc)
    return jsonable(doc)


def agreement(points) -> dict:
    """Per condition: at how many values it held, and agreed with each outcome (held
    where the loop succeeded, failed where it failed); ``counterexamples``: the values
    where it held and the study's loop failed (against sufficiency)."""
    out = {}
    for c, key in (("C1", "M_d_pd"), ("C2", "V_d_pd")):
        out[c] = {"holds": sum(p[key] for p in points), "of": len(points),
                  "agrees_with_stabilized": sum(p[key] == p["stabilized"] for p in points),
                  "agrees_with_local": sum(p[key] == p["locally_stable"] for p in points),
                  "counterexamples": [p["value"] for p in points if p[key] and not p["stabilized"]]}
    return out


def interval_text(doc) -> str:
    """"L1 in [1, 8.863] m (from the smallest L1 the family reaches)", or "every R scanned
    (...)" where M_d never changes definiteness."""
    iv, P = doc["pd_interval"], doc["parameter"]
    if not iv["intervals"]:
        return f"no {P} scanned"
    if iv["ends"] == [["scan", "scan"]]:
        return f"every {P} scanned ({iv['scanned'][0]:.3g} to {iv['scanned'][1]:.3g} m)"
    note = {"root": "", "domain": f" (from the smallest {P} the family reaches)",
            "scan": " (to the end of the scan)"}
    return " and ".join(f"{P} in [{a:.4g}, {b:.4g}] m{note[e0] or note[e1]}"
                        for (a, b), (e0, e1) in zip(iv["intervals"], iv["ends"]))


def verdict(doc) -> str:
    """One sentence: the conditions in the limit, where M_d is PD, the outcomes, and how
    often each condition agreed with them."""
    lim, ag, pts = doc["limit"], doc["agreement"], doc["points"]
    n = len(pts)
    c1, c2 = lim["M_d"]["positive_definite"], lim["V_d_hessian"]["positive_definite"]
    limits = (f"C1 and C2 both {'hold' if c1 else 'fail'}" if c1 == c2 else
              f"C1 {'holds' if c1 else 'fails'} and C2 {'holds' if c2 else 'fails'}")
    return (f"{doc['law']} on {doc['system']} ({doc['family']}): {limits} in the limit; M_d is "
            f"positive definite at the equilibrium for {interval_text(doc)}; the closed loop "
            f"stabilized at {sum(p['stabilized'] for p in pts)}/{n} values (locally stable at "
            f"{sum(p['locally_stable'] for p in pts)}/{n}); C1 held at {ag['C1']['holds']}/{n} and "
            f"agreed with the study at {ag['C1']['agrees_with_stabilized']}/{n} and with local "
            f"stability at {ag['C1']['agrees_with_local']}/{n}; C2 held at {ag['C2']['holds']}/{n} "
            f"and agreed at {ag['C2']['agrees_with_stabilized']}/{n} and "
            f"{ag['C2']['agrees_with_local']}/{n}.")


# ---- presentation ----------------------------------------------------------------
def _eigs(values) -> str:
    return "(" + ", ".join(f"{v:+.2e}" for v in values) + ")"


def table(doc) -> str:
    """The measurements as a plain-text table, the limits, the PD interval and the verdict."""
    P = f"{doc['parameter']} [m]"
    lines = [f"{doc['system']} -> {doc['target']} under {doc['law']} ({doc['family']}); M_d and "
             f"V_d in ({', '.join(doc['coordinates'])}) at the equilibrium",
             f"{P:>10}  {'eig M_d':<24}{'C1':<5}{'eig Hess V_d':<24}{'C2':<5}"
             f"{'stabilized':<12}{'max Re eig':>11}  {doc['angle']} PD half-width"]
    yes = {True: "yes", False: "no"}
    for p in doc["points"]:
        lines.append(f"{p['value']:>10.4g}  {_eigs(p['M_d_eigenvalues']):<24}{yes[p['M_d_pd']]:<5}"
                     f"{_eigs(p['V_d_hessian_eigenvalues']):<24}{yes[p['V_d_pd']]:<5}"
                     f"{yes[p['stabilized']]:<12}{p['spectral_abscissa']:>11.2e}  "
                     f"{p['M_d_pd_half_width']:.3f} rad")
    lim = doc["limit"]
    lines += [f"{'limit':>10}  {_eigs(lim['M_d']['eigenvalues']):<24}"
              f"{yes[lim['M_d']['positive_definite']]:<5}"
              f"{_eigs(lim['V_d_hessian']['eigenvalues']):<24}"
              f"{yes[lim['V_d_hessian']['positive_definite']]:<5}",
              f"limit M_d = {lim['M_d']['symbolic']} (det {lim['M_d']['determinant']:.3e}); "
              f"Hess V_d = {lim['V_d_hessian']['symbolic']}",
              f"M_d positive definite at the equilibrium for {interval_text(doc)}",
              doc["verdict"]]
    return "\n".join(lines)


def _cells(x) -> list[tuple]:
    """Per value, the log-scale cell around it: from the geometric midpoint with the
    previous value to that with the next (the ends mirrored)."""
    mids = np.sqrt(np.multiply(x[:-1], x[1:])).tolist()
    lo = [x[0] ** 2 / mids[0]] + mids
    return list(zip(lo, mids + [x[-1] ** 2 / mids[-1]]))


def _outcomes(ax, pts) -> None:
    """The strip above a panel: per value, the study's verdict and the local one (green o:
    success, red x: failure)."""
    for row, key in ((1, "stabilized"), (0, "locally_stable")):
        for ok, style in ((True, "o"), (False, "x")):
            xs = [p["value"] for p in pts if p[key] == ok]
            ax.plot(xs, [row] * len(xs), style, color="tab:green" if ok else "red", mew=2)
    ax.set_yticks([0, 1], ["locally stable", "study: stabilized"], fontsize=7)
    ax.set_ylim(-0.6, 1.6)
    ax.grid(True, axis="x", which="both", alpha=0.3)


def plot(doc, path: str) -> None:
    """Eigenvalues of M_d and of V_d's Hessian at the equilibrium against P (log x,
    symlog y), the limits dashed, shaded where the condition fails, dotted where M_d
    changes definiteness; above each, the closed loop's outcome per value."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..output.figures import save

    pts, lim = doc["points"], doc["limit"]
    x = [p["value"] for p in pts]
    fig, axes = plt.subplots(2, 2, figsize=(10, 5), height_ratios=[1, 5], sharex="col",
                             layout="constrained")
    for col, (key, lkey, c, name) in enumerate((("M_d_eigenvalues", "M_d", "M_d_pd", "M_d"),
                                                ("V_d_hessian_eigenvalues", "V_d_hessian", "V_d_pd",
                                                 "Hess V_d"))):
        strip, ax = axes[0, col], axes[1, col]
        _outcomes(strip, pts)
        strip.set_title(f"{'C1' if col == 0 else 'C2'}: {name} positive definite "
                        f"({'holds' if lim[lkey]['positive_definite'] else 'fails'} in the limit)",
                        fontsize=9)
        eig = np.array([p[key] for p in pts])
        for j in range(eig.shape[1]):
            line, = ax.plot(x, eig[:, j], "o-", label=f"eigenvalue {j + 1}")
            ax.axhline(lim[lkey]["eigenvalues"][j], color=line.get_color(), ls="--", lw=0.8,
                       label=f"limit {j + 1}")
        for p, (a, b) in zip(pts, _cells(x)):
            if not p[c]:
                ax.axvspan(a, b, color="0.85", zorder=0)
        for v in (v for iv in doc["pd_interval"]["intervals"] for v in iv):
            if x[0] / 10 < v < x[-1] * 10:
                ax.axvline(v, color="gray", ls=":", lw=1)
        ax.set_xscale("log")
        ax.set_yscale("symlog", linthresh=1e-7)
        ax.margins(y=0.08)
        ax.set_xlabel(f"growth parameter {doc['parameter']} [m]")
        ax.set_ylabel(f"eigenvalues of {name} at the equilibrium")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"{doc['system']} -> {doc['target']}, {doc['law']} ({doc['family']}); shaded: "
                 f"the condition fails; dotted: M_d changes definiteness", fontsize=10)
    save(fig, path)
