"""Chapter 5's scenarios: the pendubot under IDA-PBC (section 5.3).

The IDA-PBC law (eq 5.2.1, gains varphi = 500, k = 0.0033, k_p = 30,
k_v = 20) stabilizes the full and dimensionless pendubot from q1 = pi - 1.1,
q2 = 1.1, but slowly: its linearization has a mode with time constant ~113 s
(link 2 is upright within ~0.01 rad throughout while link 1 creeps home), so the
runs last 600 s. The dimensionless run uses the section 5.3 gains (rounded to
4 digits; they reproduce the full run to ~1e-4). The morphed law 5.2.31 on the
morphed equations from rho = 3/L2, q2 = pi/6 (theta = -pi/6) falls, as the
thesis says.
"""
from __future__ import annotations

import math

from controllers.pendubot_ida_pbc import IdaPbcGainsN

from ... import systems as S
from ..scenario import Scenario


def scenarios() -> list[Scenario]:
    pb = S.get("pendubot")
    gamma, L2 = pb.scaling().gamma, pb.params.L2
    gains = "varphi = 500, k = 0.0033, k_p = 30, k_v = 20, q_d1 = pi"
    return [
        Scenario("pendubot_full", "5.3", "pendubot", "full", "ida_pbc",
                 (math.pi - 1.1, 1.1), (0.0, 0.0), 600.0,
                 "stabilizes", goal=(math.pi, 0.0),
                 note=f"eq 5.2.1 on 5.1.11-5.1.12; {gains}; a ~113 s mode makes it slow (Figure 5.2)"),
        Scenario("pendubot_dimensionless", "5.3", "pendubot", "dimensionless", "ida_pbc",
                 (4.4, 1.1), (0.0, 0.0), 600.0 / gamma, "stabilizes", goal=(math.pi, 0.0),
                 gains=IdaPbcGainsN(),
                 note="eq 5.2.25 (5.2.23 and 5.2.25 corrected) on 5.1.29-5.1.32; varphi_n = 125, "
                      "k_pn = 1.5291, k_vn = 1.1288; rho = 4.4, q2 = 1.1 (Figure 5.2)"),
        Scenario("pendubot_morphed", "5.3", "pendubot", "morphed", "ida_pbc",
                 (3.0 / L2, -math.pi / 6), (0.0, 0.0), 20.0 / gamma, "fails", gains=IdaPbcGainsN(),
                 note="eq 5.2.31 as printed on 5.1.37-5.1.40 (the cart-pole's MuJoCo model at the "
                      "tip-family limit, k1 = m1/m2 = 2); rho = 3/L2, q2 = pi/6 so theta = -pi/6. "
                      "5.2.31 is not the limit of 5.2.25 (see errata), and without theta' "
                      "feedback no sign of its damping stabilizes the cart"),
        Scenario("pendubot_morphed_theta_plus", "5.3", "pendubot", "morphed", "ida_pbc",
                 (3.0 / L2, math.pi / 6), (0.0, 0.0), 20.0 / gamma, "fails", gains=IdaPbcGainsN(),
                 note="as pendubot_morphed with theta = +pi/6, the other reading of 'q2 = pi/6' "
                      "(the initial state written in the cart's angle): the mirror image, it "
                      "falls too"),
    ]
