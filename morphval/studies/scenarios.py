"""The thesis's closed-loop simulations as named scenarios, run in MuJoCo, with verdicts.

Each scenario states its system, form, controller and gains, initial state
and duration (long enough to settle), runs in MuJoCo (joint variant, RK4 at
1e-3 s; a dimensionless or morphed run steps the dimensional model and maps
the state, see ``simulate``), and is judged:

* every verdict is taken in the dimensional coordinates and seconds (a
  dimensionless or morphed trajectory mapped back through the scaling of the
  system whose MuJoCo model ran), so the forms are judged alike;
* ``stabilized``: the run did not diverge and, over its last
  ``SETTLE_WINDOW`` of the duration, every coordinate stayed within
  ``SETTLE_BAND`` of the goal (rad, or m for the cart);
* ``settling_time``: the first time [s] after which the error stays within
  the band (None if it never settles);
* ``final_error``: max |q - q_goal| at the end; ``peak_input``: max |u| in N
  or N m.

``agrees_with_thesis`` compares ``stabilized`` with the thesis's claim;
where the two are known to differ the scenario says why
(``explained_disagreement``), and ``passed`` accepts that finding.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from controllers.controlled_lagrangian import ROTARY_GAINS, CartPoleCL, CLGains, RotaryPendulumCL

from .. import systems as S
from ..sim.simulate import Trajectory, simulate

#: |q - q_goal| below this (rad, or the form's length unit) counts as settled. The
#: thesis's figures end with errors of ~1e-3; 0.02 is the usual 2 % band on
#: initial errors of ~1.
SETTLE_BAND = 0.02
#: the band must hold over this last fraction of the run
SETTLE_WINDOW = 0.2


@dataclass
class Scenario:
    name: str
    section: str
    system: str
    form: str
    controller: str
    make_controller: Callable
    q0: tuple
    qd0: tuple
    duration: float
    thesis_claim: str
    goal: tuple = (0.0, 0.0)  # in the dimensional coordinates
    params: dict = field(default_factory=dict)
    note: str = ""
    make_plant: Callable | None = None
    family: str | None = None
    #: where MuJoCo is expected to contradict the thesis, why (a finding, not a failure)
    disagreement: str = ""

    def system_object(self) -> S.System:
        return S.get(self.system, **self.params)


def run(scenario: Scenario, *, engine: str = "mujoco") -> tuple[dict, Trajectory]:
    """Simulate ``scenario`` and judge it; returns (verdict, trajectory)."""
    system = scenario.system_object()
    plant = scenario.make_plant(system) if scenario.make_plant else None
    traj = simulate(system, form=scenario.form, engine=engine,
                    controller=scenario.make_controller(system), q0=scenario.q0,
                    qd0=scenario.qd0, duration=scenario.duration, plant=plant,
                    family=scenario.family, sample=min(scenario.duration / 2000, 1e-2))
    return verdict(scenario, traj), traj


def dimensional(scenario: Scenario, traj: Trajectory):
    """(t [s], q, u) of a trajectory in the dimensional coordinates of its model."""
    if traj.form == "full":
        return traj.t, traj.q, traj.u
    system = scenario.system_object()
    model = S.SYSTEMS[system.target](system.target_params(scenario.family)) \
        if traj.form == "morphed" else system
    sc = model.scaling()
    return traj.t * sc.gamma, traj.q / sc.S + sc.q0, traj.u / sc.s_u


def verdict(scenario: Scenario, traj: Trajectory) -> dict:
    t, q, u = dimensional(scenario, traj)
    err = np.max(np.abs(q - np.asarray(scenario.goal)), axis=1)
    outside = np.flatnonzero(err > SETTLE_BAND)
    window = t >= t[-1] - SETTLE_WINDOW * (t[-1] - t[0])
    settled = (not traj.diverged and traj.t[-1] >= scenario.duration * (1 - 1e-9)
               and bool(np.all(err[window] <= SETTLE_BAND)))
    settling = None
    if settled:
        settling = float(t[outside[-1] + 1]) if len(outside) else 0.0
    claim_stable = scenario.thesis_claim == "stabilizes"
    return {"name": scenario.name, "section": scenario.section, "system": scenario.system,
            "form": scenario.form, "controller": scenario.controller,
            "engine": traj.engine, "thesis_claim": scenario.thesis_claim,
            "stabilized": settled, "agrees_with_thesis": settled == claim_stable,
            "settling_time": settling, "final_error": float(err[-1]),
            "peak_input": float(np.max(np.abs(u))) if u.size else 0.0,
            "status": traj.status, "diverged_at": traj.diverged_at, "cause": traj.cause,
            "q0": list(scenario.q0), "qd0": list(scenario.qd0), "duration": scenario.duration,
            "explained_disagreement": scenario.disagreement,
            "passed": settled == claim_stable or bool(scenario.disagreement) and not settled,
            "note": scenario.note}


# --------------------------------------------------------------------------
def _cart_pole_scenarios():
    cp = S.get("cart_pole")
    l, gamma = cp.params.l, cp.scaling().gamma
    gains = CLGains()
    return [
        Scenario("cart_pole_full", "4.1.5", "cart_pole", "full", "controlled_lagrangian",
                 lambda s: CartPoleCL(s, "full", gains), (3.0, np.pi / 6), (0.0, 0.0), 60.0,
                 "stabilizes", note="c = 0.015 1/s, kappa = 20, epsilon = 1e-5, xi = -0.02; "
                 "x = 3 m, theta = pi/6 (Figure 4.2)"),
        Scenario("cart_pole_dimensionless", "4.1.5", "cart_pole", "dimensionless",
                 "controlled_lagrangian", lambda s: CartPoleCL(s, "dimensionless", gains),
                 (3.0 / l, np.pi / 6), (0.0, 0.0), 60.0 / gamma, "stabilizes",
                 note="eq 4.1.22 on eqs 4.1.11-4.1.12; rho = x/l = 3/l (Figure 4.2)"),
    ]


def _rotary_scenarios():
    rp = S.get("rotary_pendulum")
    l, R, gamma = rp.params.l, rp.params.R, rp.scaling().gamma
    cart_gains = CLGains()
    out = []
    for mode in ("exact", "predictor"):
        sfx = "" if mode == "exact" else "_predictor"
        how = ("u1 from the exact solve for the arm acceleration" if mode == "exact" else
               "u1 from Appendix D.2's predictor (phi'' under u2 alone)")
        out.append(Scenario(
            f"rotary_pendulum_full{sfx}", "4.2.5", "rotary_pendulum", "full",
            "controlled_lagrangian", lambda s, m=mode: RotaryPendulumCL(s, "full", ROTARY_GAINS, m),
            (1.0, 1.0), (2.0, 2.0), 60.0, "stabilizes",
            note=f"kappa = 25, c = 0.015, epsilon = 1e-5, xi = -0.02; phi = theta = 1, "
                 f"rates 2 (Figure 4.4); {how}"))
    out.append(Scenario(
        "rotary_pendulum_dimensionless", "4.2.5", "rotary_pendulum", "dimensionless",
        "controlled_lagrangian", lambda s: RotaryPendulumCL(s, "dimensionless", ROTARY_GAINS),
        (R / l, 1.0), (2 * R * gamma / l, 2 * gamma), 60.0 / gamma, "stabilizes",
        note="eq 4.2.27; rho = R/l, rho' = 2 R sqrt(l/g)/l, theta = 1, theta' = 2 sqrt(l/g)"))
    for kappa, why in ((20.0, "the cart's constants, as section 4.3.2 says"),
                       (25.0, "the rotary pendulum's kappa, the other reading")):
        out.append(Scenario(
            f"rotary_pendulum_morphed_kappa{int(kappa)}", "4.3.2", "rotary_pendulum", "morphed",
            "controlled_lagrangian",
            lambda s, k=kappa: RotaryPendulumCL(s, "morphed", CLGains(kappa=k)),
            (3.0 / l, np.pi / 6), (0.0, 0.0), 60.0 / gamma, "stabilizes",
            note=f"eqs 4.3.5-4.3.8 on 4.3.3-4.3.4 (the cart-pole's MuJoCo model at the limit); "
                 f"kappa = {kappa:g}: {why}; rho = 3/l, theta = pi/6 (Figure 4.5)"))
    return out


def all_scenarios() -> list[Scenario]:
    out = _cart_pole_scenarios() + _rotary_scenarios()
    from . import scenarios_arms

    return out + scenarios_arms.scenarios()


def by_name() -> dict[str, Scenario]:
    return {s.name: s for s in all_scenarios()}
