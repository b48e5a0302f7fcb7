"""The pendubot's (section 5.3) and the two-link arm's (section 6.5) scenarios.

Pendubot. The IDA-PBC law (eq 5.2.1, gains varphi = 500, k = 0.0033, k_p = 30,
k_v = 20) stabilizes the full and dimensionless pendubot from q1 = pi - 1.1,
q2 = 1.1, but slowly: its linearization has a mode with time constant ~113 s
(link 2 is upright within ~0.01 rad throughout while link 1 creeps home), so the
runs last 600 s. The dimensionless run uses the section 5.3 gains (rounded to
4 digits; they reproduce the full run to ~1e-4). The morphed law 5.2.31 on the
morphed equations from rho = 3/L2, q2 = pi/6 (theta = -pi/6) falls, as the
thesis says.

Two-link arm. The thesis writes the unknown load into the controller's
nominal parameters sigma_0 (eq 6.2.15) and simulates the bare arm (Appendix
F), so the "thesis" scenarios do that (``nominal="loaded"``); the physical
reading, a bare-arm controller on the loaded arm, runs too
(``two_link_full_load_on_plant``) and does not converge with the thesis's
gains: it settles ~0.31 rad off, because near the upright the regressor's
gravity columns vanish and the robust term adds no stiffness there. Delta m2
is 2 kg in section 6.5 and 5 kg in Appendix F: both run. The initial state,
q1 = 1.1 - pi/2 measured from +y, is q1 = 1.1 rad from +X.
"""
from __future__ import annotations

import math

from controllers.pendubot_ida_pbc import IdaPbcDimensionless, IdaPbcGainsN, IdaPbcMorphed, for_system
from controllers.two_link_robust import (APPENDIX_F_LOAD, Load, RobustDimensionless, RobustFull,
                                         RobustMorphed)

from .. import systems as S
from .scenarios import Scenario

UPRIGHT = (math.pi / 2, 0.0)


def _two_link():
    arm = S.get("two_link")
    L1, L2, gamma = arm.params.L1, arm.params.L2, arm.scaling().gamma
    dq1 = 1.1 - math.pi / 2
    common = "K = lambda = I, epsilon_2Li = 1, Delta_L2 = 0.125 m; q1 = 1.1 rad (1.1 - pi/2 from +y)"
    loaded_plant = lambda s: S.get("two_link", **RobustFull(s, nominal="bare").plant_params.asdict())  # noqa: E731
    return [
        Scenario("two_link_full", "6.5", "two_link", "full", "robust",
                 lambda s: RobustFull(s, load=Load()), (1.1, 0.0), (0.0, 0.0), 20.0,
                 "stabilizes", goal=UPRIGHT,
                 note=f"eq 6.2.6 on 6.1.17-6.1.20, Delta m2 = 2 kg (section 6.5), the load in "
                      f"the controller's sigma_0 as the thesis has it; {common} (Figure 6.2)"),
        Scenario("two_link_full_appendix_f_load", "6.5", "two_link", "full", "robust",
                 lambda s: RobustFull(s, load=APPENDIX_F_LOAD), (1.1, 0.0), (0.0, 0.0), 20.0,
                 "stabilizes", goal=UPRIGHT,
                 note=f"as two_link_full with Appendix F's Delta m2 = 5 kg; {common}"),
        Scenario("two_link_dimensionless", "6.5", "two_link", "dimensionless", "robust",
                 lambda s: RobustDimensionless(s, load=Load()), (dq1 * L1 / L2, 0.0), (0.0, 0.0),
                 20.0 / gamma, "stabilizes", goal=UPRIGHT,
                 note=f"eqs 6.3.27-6.3.28 (K_1n corrected) on 6.3.13-6.3.16, rho = (1.1 - pi/2) "
                      f"L1/L2; {common} (Figure 6.2)"),
        Scenario("two_link_morphed", "6.5", "two_link", "morphed", "robust",
                 lambda s: RobustMorphed(s, load=Load()), (dq1, 0.0), (0.0, 0.0), 150.0 / gamma,
                 "stabilizes",
                 note="eqs 6.4.7-6.4.8 on the fully actuated cart-pole (6.4.3-6.4.6, its MuJoCo "
                      "model at the tip-family limit, k1 = m1/m2), rho = 1.1 - pi/2 (Figure 6.3); "
                      "the thesis notes the response is slow: it settles in ~70 s"),
        Scenario("two_link_full_load_on_plant", "6.5", "two_link", "full", "robust",
                 lambda s: RobustFull(s, load=Load(), nominal="bare"), (1.1, 0.0), (0.0, 0.0),
                 20.0, "stabilizes", goal=UPRIGHT, make_plant=loaded_plant,
                 disagreement="the thesis's result needs the load in the controller's model: on "
                              "the physically loaded arm a bare-arm controller leaves a ~0.31 rad "
                              "offset (the robust term adds no stiffness at the upright)",
                 note=f"the physical reading: the controller knows the bare arm, the MuJoCo arm "
                      f"carries m2 + 2 kg at L2 + 0.125 m; {common}"),
    ]


def _pendubot():
    pb = S.get("pendubot")
    gamma, L2 = pb.scaling().gamma, pb.params.L2
    gains = "varphi = 500, k = 0.0033, k_p = 30, k_v = 20, q_d1 = pi"
    return [
        Scenario("pendubot_full", "5.3", "pendubot", "full", "ida_pbc",
                 lambda s: for_system(s, "full"), (math.pi - 1.1, 1.1), (0.0, 0.0), 600.0,
                 "stabilizes", goal=(math.pi, 0.0),
                 note=f"eq 5.2.1 on 5.1.11-5.1.12; {gains}; a ~113 s mode makes it slow (Figure 5.2)"),
        Scenario("pendubot_dimensionless", "5.3", "pendubot", "dimensionless", "ida_pbc",
                 lambda s: IdaPbcDimensionless(s.dimensionless_groups(), IdaPbcGainsN()), (4.4, 1.1), (0.0, 0.0),
                 600.0 / gamma, "stabilizes", goal=(math.pi, 0.0),
                 note="eq 5.2.25 (5.2.23 and 5.2.25 corrected) on 5.1.29-5.1.32; varphi_n = 125, "
                      "k_pn = 1.5291, k_vn = 1.1288; rho = 4.4, q2 = 1.1 (Figure 5.2)"),
        Scenario("pendubot_morphed", "5.3", "pendubot", "morphed", "ida_pbc",
                 lambda s: IdaPbcMorphed(s.cart_mass_ratio(), IdaPbcGainsN()), (3.0 / L2, -math.pi / 6),
                 (0.0, 0.0), 20.0 / gamma, "fails",
                 note="eq 5.2.31 as printed on 5.1.37-5.1.40 (the cart-pole's MuJoCo model at the "
                      "tip-family limit, k1 = m1/m2 = 2); rho = 3/L2, q2 = pi/6 so theta = -pi/6. "
                      "5.2.31 is not the limit of 5.2.25 (see errata), and without theta' "
                      "feedback no sign of its damping stabilizes the cart"),
        Scenario("pendubot_morphed_theta_plus", "5.3", "pendubot", "morphed", "ida_pbc",
                 lambda s: IdaPbcMorphed(s.cart_mass_ratio(), IdaPbcGainsN()), (3.0 / L2, math.pi / 6),
                 (0.0, 0.0), 20.0 / gamma, "fails",
                 note="as pendubot_morphed with theta = +pi/6, the other reading of 'q2 = pi/6' "
                      "(the initial state written in the cart's angle): the mirror image, it "
                      "falls too"),
    ]


def scenarios() -> list[Scenario]:
    return _pendubot() + _two_link()
