"""Chapter 6's scenarios: the two-link arm under the robust law (section 6.5).

The thesis writes the unknown load into the controller's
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

from controllers.two_link_robust import APPENDIX_F_LOAD, RobustFull

from ... import systems as S
from ..scenario import Scenario

UPRIGHT = (math.pi / 2, 0.0)


def scenarios() -> list[Scenario]:
    arm = S.get("two_link")
    L1, L2, gamma = arm.params.L1, arm.params.L2, arm.scaling().gamma
    dq1 = 1.1 - math.pi / 2
    common = "K = lambda = I, epsilon_2Li = 1, Delta_L2 = 0.125 m; q1 = 1.1 rad (1.1 - pi/2 from +y)"
    loaded_plant = lambda s: S.get("two_link", **RobustFull(s, nominal="bare").plant_params.asdict())  # noqa: E731
    return [
        Scenario("two_link_full", "6.5", "two_link", "full", "robust",
                 (1.1, 0.0), (0.0, 0.0), 20.0, "stabilizes", goal=UPRIGHT,
                 note=f"eq 6.2.6 on 6.1.17-6.1.20, Delta m2 = 2 kg (section 6.5), the load in "
                      f"the controller's sigma_0 as the thesis has it; {common} (Figure 6.2)"),
        Scenario("two_link_full_appendix_f_load", "6.5", "two_link", "full", "robust",
                 (1.1, 0.0), (0.0, 0.0), 20.0, "stabilizes", goal=UPRIGHT,
                 options={"load": APPENDIX_F_LOAD},
                 note=f"as two_link_full with Appendix F's Delta m2 = 5 kg; {common}"),
        Scenario("two_link_dimensionless", "6.5", "two_link", "dimensionless", "robust",
                 (dq1 * L1 / L2, 0.0), (0.0, 0.0), 20.0 / gamma, "stabilizes", goal=UPRIGHT,
                 note=f"eqs 6.3.27-6.3.28 (K_1n corrected) on 6.3.13-6.3.16, rho = (1.1 - pi/2) "
                      f"L1/L2; {common} (Figure 6.2)"),
        Scenario("two_link_morphed", "6.5", "two_link", "morphed", "robust",
                 (dq1, 0.0), (0.0, 0.0), 150.0 / gamma, "stabilizes",
                 note="eqs 6.4.7-6.4.8 on the fully actuated cart-pole (6.4.3-6.4.6, its MuJoCo "
                      "model at the tip-family limit, k1 = m1/m2), rho = 1.1 - pi/2 (Figure 6.3); "
                      "the thesis notes the response is slow: it settles in ~70 s"),
        Scenario("two_link_full_load_on_plant", "6.5", "two_link", "full", "robust",
                 (1.1, 0.0), (0.0, 0.0), 20.0, "stabilizes", goal=UPRIGHT,
                 options={"nominal": "bare"}, make_plant=loaded_plant,
                 disagreement="the thesis's result needs the load in the controller's model: on "
                              "the physically loaded arm a bare-arm controller leaves a ~0.31 rad "
                              "offset (the robust term adds no stiffness at the upright)",
                 note=f"the physical reading: the controller knows the bare arm, the MuJoCo arm "
                      f"carries m2 + 2 kg at L2 + 0.125 m; {common}"),
    ]
