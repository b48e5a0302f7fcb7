"""Tower crane (beyond the thesis: issue 18's morphs in three dimensions); morphs to a
bridge crane.

The jib slews about the vertical at phi with its mass m_j at radius R, where the
trolley's track is centred; the trolley m_t runs r along the jib; the load m_p hangs
from it on a cable l as a spherical pendulum in two angles, theta about the jib's
radial axis and psi as turned (``mechanism.examples.TOWER_CRANE``); the slewing torque
tau and the trolley's force F. As R grows with everything else held, the slewing path
straightens: rho = phi R / l, the jib a bridge of mass m_j running along the tangent,
the trolley's track across it, the load swinging in both axes: ``bridge_crane``
(``mechanism.examples.BRIDGE_CRANE``), the slewing torque over R the bridge's force.
The trolley at R + r turns the jib's inertia (R + r)^2 into R^2 (1 + r/R)^2, so the
limit is approached with order 1 (the rotary pendulum's 2 without a trolley). The
load hangs at the state 0, where the LQR of both inputs stabilizes it.
"""
from __future__ import annotations

from .. import examples
from ..system import described, growth

BridgeCrane = described(examples.BRIDGE_CRANE, name="bridge_crane", title="bridge crane",
                        section="7.2.4", reference_length="l", reference_mass="m_p",
                        default_controller="lqr", closed_loop_state=(0.0, 0.0, 0.4, 0.3))

TowerCrane = described(
    examples.TOWER_CRANE, name="tower_crane", title="tower crane", section="7.2.4",
    reference_length="l", reference_mass="m_p", grow="R",
    families=(growth("fixed", "R", "R grows, every other parameter held", 1),),
    target=BridgeCrane, default_controller="lqr",
    closed_loop_state=(0.0, 0.0, 0.4, 0.3))
TowerCraneParams, BridgeCraneParams = TowerCrane.Params, BridgeCrane.Params
