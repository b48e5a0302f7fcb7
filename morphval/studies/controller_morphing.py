"""Controller morphing, section 5.3: the pendubot's desired mass matrix M_d as L1 grows.

IDA-PBC needs M_d positive definite. With the dimensionless gains held (the
section 5.3 values), M_dn (eq 5.2.13) is tracked over q2 in [-pi, pi] at each
L1: its smaller eigenvalue and determinant at the upright (q2 = 0), and the
half-width of the q2 interval around 0 where it is positive definite (already
at the thesis's L1 = 2 m it is so only for |q2| < 1.23 rad: Delta_d = 0
there, the law's singularity). The interval shrinks as L1 grows and vanishes
between L1 = 7 and 10 m; in the limit M_dn is eq 5.3.2, [[k varphi_n,
k (k1+1)], [k (k1+1), 0]], with determinant -k^2 (k1+1)^2 < 0: indefinite,
which is why the morphed law fails.
"""
from __future__ import annotations

import numpy as np

from controllers import pendubot_ida_pbc as ida

from ..systems import SYSTEMS

Q2 = np.linspace(-np.pi, np.pi, 721)


def desired_mass_track(values, family: str = "tip") -> dict:
    """Per L1: min over q2 of M_dn's smaller eigenvalue and of its determinant."""
    base = SYSTEMS["pendubot"]()
    gains = ida.IdaPbcGainsN()
    rows = []
    for L1 in values:
        groups = base.grow(L1, family).dimensionless_groups()
        eig = np.array([np.linalg.eigvalsh(ida.desired_mass_matrix_n(groups, gains, q2)) for q2 in Q2])
        det = np.array([np.linalg.det(ida.desired_mass_matrix_n(groups, gains, q2)) for q2 in Q2])
        pd = eig[:, 0] > 0
        mid = len(Q2) // 2
        width = 0.0
        if pd[mid]:
            outside = np.flatnonzero(~pd[mid:])
            width = float(Q2[mid + outside[0]]) if len(outside) else float(np.pi)
        rows.append({"L1": float(L1), "eigenvalues_upright": eig[mid].tolist(),
                     "determinant_upright": float(det[mid]), "min_determinant": float(det.min()),
                     "positive_definite_upright": bool(pd[mid]), "pd_half_width": width})
    limit = ida.desired_mass_matrix_m(base.cart_mass_ratio(family), gains)
    first_indefinite = next((r["L1"] for r in rows if not r["positive_definite_upright"]), None)
    return {"family": family, "gains": gains.__dict__, "points": rows,
            "limit": {"matrix": limit.tolist(), "eigenvalues": np.linalg.eigvalsh(limit).tolist(),
                      "determinant": float(np.linalg.det(limit))},
            "first_indefinite_L1": first_indefinite}
