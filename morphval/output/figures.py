"""Reproductions of the thesis's Figures 4.2, 4.4, 4.5, 5.2, 6.2 and 6.3 from the
MuJoCo scenario runs (``scenarios``), each dimensionless or morphed run drawn
on the dimensional axes the thesis uses (time times gamma, coordinates mapped
back through Tables 4.1, 5.1, 6.1).
"""
from __future__ import annotations

import os

import numpy as np

#: figure -> (title, [(scenario, label, style)], [(coordinate index, y label)])
FIGURES = {
    "figure_4_2": ("Figure 4.2: cart-pole, full vs dimensionless",
                   [("cart_pole_full", "full", "-k"), ("cart_pole_dimensionless", "dimensionless", "--r")],
                   [(0, "x [m]  (rho l)"), (1, "theta [rad]")]),
    "figure_4_4": ("Figure 4.4: rotary pendulum, full vs dimensionless",
                   [("rotary_pendulum_full", "full", "-k"),
                    ("rotary_pendulum_dimensionless", "dimensionless", "--r")],
                   [(0, "phi [rad]  (rho l/R)"), (1, "theta [rad]")]),
    "figure_4_5": ("Figure 4.5: cart-pole vs morphed rotary pendulum",
                   [("cart_pole_full", "inverted pendulum cart", "-k"),
                    ("rotary_pendulum_morphed_kappa20", "morphed rotary pendulum", "--r")],
                   [(0, "x [m]  (rho l)"), (1, "theta [rad]")]),
    "figure_5_2": ("Figure 5.2: pendubot, full vs dimensionless",
                   [("pendubot_full", "full", "-k"), ("pendubot_dimensionless", "dimensionless", "--r")],
                   [(0, "q1 [rad]  (pi - rho L2/L1)"), (1, "q2 [rad]")]),
    "figure_6_2": ("Figure 6.2: two-link arm, full vs dimensionless",
                   [("two_link_full", "full", "-k"), ("two_link_dimensionless", "dimensionless", "--r")],
                   [(0, "q1 [rad]  (pi/2 + rho L2/L1)"), (1, "q2 [rad]")]),
    "figure_6_3": ("Figure 6.3: morphed two-link arm (fully actuated cart-pole)",
                   [("two_link_morphed", "morphed", "-k")],
                   [(0, "x [m]  (rho L2)"), (1, "theta [rad]")]),
}


def draw(runs: dict, out: str) -> list[str]:
    """Write every figure whose scenarios are in ``runs`` (name -> (scenario, verdict,
    trajectory)); returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for key, (title, curves, panels) in FIGURES.items():
        if not all(name in runs for name, _, _ in curves):
            continue
        fig, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 3.4))
        for ax, (i, ylabel) in zip(np.atleast_1d(axes), panels):
            for name, label, style in curves:
                scenario, verdict, traj = runs[name]
                dim = traj.dimensional()
                ax.plot(dim.t, dim.q[:, i], style, lw=1.2, label=label)
            ax.set_xlabel("t [s]  (dimensionless time x gamma)")
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        fig.suptitle(title + " (MuJoCo)", fontsize=10)
        fig.tight_layout()
        path = os.path.join(out, key + ".png")
        fig.savefig(path, dpi=100)
        plt.close(fig)
        paths.append(path)
    return paths
