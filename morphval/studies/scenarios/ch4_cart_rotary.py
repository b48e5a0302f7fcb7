"""Chapter 4's scenarios: the cart-pole (section 4.1.5), the rotary pendulum (4.2.5)
and the morphed rotary pendulum (4.3.2), under the controlled-Lagrangian laws."""
from __future__ import annotations

import numpy as np

from controllers.controlled_lagrangian import CLGains

from ... import systems as S
from ..scenario import Scenario


def _cart_pole():
    cp = S.get("cart_pole")
    l, gamma = cp.params.l, cp.scaling().gamma
    return [
        Scenario("cart_pole_full", "4.1.5", "cart_pole", "full", "controlled_lagrangian",
                 (3.0, np.pi / 6), (0.0, 0.0), 60.0, "stabilizes",
                 note="c = 0.015 1/s, kappa = 20, epsilon = 1e-5, xi = -0.02; "
                 "x = 3 m, theta = pi/6 (Figure 4.2)"),
        Scenario("cart_pole_dimensionless", "4.1.5", "cart_pole", "dimensionless",
                 "controlled_lagrangian", (3.0 / l, np.pi / 6), (0.0, 0.0), 60.0 / gamma,
                 "stabilizes", note="eq 4.1.22 on eqs 4.1.11-4.1.12; rho = x/l = 3/l (Figure 4.2)"),
    ]


def _rotary_pendulum():
    rp = S.get("rotary_pendulum")
    l, R, gamma = rp.params.l, rp.params.R, rp.scaling().gamma
    out = []
    for law, how in (("controlled_lagrangian", "u1 from the exact solve for the arm acceleration"),
                     ("controlled_lagrangian_predictor",
                      "u1 from Appendix D.2's predictor (phi'' under u2 alone)")):
        sfx = law[len("controlled_lagrangian"):]
        out.append(Scenario(
            f"rotary_pendulum_full{sfx}", "4.2.5", "rotary_pendulum", "full", law,
            (1.0, 1.0), (2.0, 2.0), 60.0, "stabilizes",
            note=f"kappa = 25, c = 0.015, epsilon = 1e-5, xi = -0.02; phi = theta = 1, "
                 f"rates 2 (Figure 4.4); {how}"))
    out.append(Scenario(
        "rotary_pendulum_dimensionless", "4.2.5", "rotary_pendulum", "dimensionless",
        "controlled_lagrangian", (R / l, 1.0), (2 * R * gamma / l, 2 * gamma), 60.0 / gamma,
        "stabilizes",
        note="eq 4.2.27; rho = R/l, rho' = 2 R sqrt(l/g)/l, theta = 1, theta' = 2 sqrt(l/g)"))
    for kappa, why in ((20.0, "the cart's constants, as section 4.3.2 says"),
                       (25.0, "the rotary pendulum's kappa, the other reading")):
        out.append(Scenario(
            f"rotary_pendulum_morphed_kappa{int(kappa)}", "4.3.2", "rotary_pendulum", "morphed",
            "controlled_lagrangian", (3.0 / l, np.pi / 6), (0.0, 0.0), 60.0 / gamma,
            "stabilizes", gains=CLGains(kappa=kappa),
            note=f"eqs 4.3.5-4.3.8 on 4.3.3-4.3.4 (the cart-pole's MuJoCo model at the limit); "
                 f"kappa = {kappa:g}: {why}; rho = 3/l, theta = pi/6 (Figure 4.5)"))
    return out


def scenarios() -> list[Scenario]:
    return _cart_pole() + _rotary_pendulum()
