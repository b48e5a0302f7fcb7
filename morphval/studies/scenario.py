"""The thesis's closed-loop simulations as named scenarios, run in MuJoCo, with verdicts.

Each scenario states its system, form, control law (a name that
``controllers.make`` builds, with its gains and options), initial state and
duration (long enough to settle), runs in MuJoCo (joint variant, RK4 at 1e-3
s; a dimensionless or morphed run steps the dimensional model and maps the
state, see ``sim.simulate``), and is judged:

* every verdict is taken in the dimensional coordinates and seconds
  (``Trajectory.dimensional``), so the forms are judged alike;
* ``stabilized``: the one judgement of ``studies.verdict``;
* ``settling_time``: the first time [s] after which the error stays within
  the band (None if it never settles);
* ``final_error``: max |q - q_goal| at the end; ``peak_input``: max |u| in N
  or N m.

``agrees_with_thesis`` compares ``stabilized`` with the thesis's claim;
where the two are known to differ the scenario says why
(``explained_disagreement``), and ``passed`` accepts that finding. The
scenarios themselves live by chapter in ``studies.scenarios``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

import controllers

from .. import systems as S
from ..sim.simulate import Trajectory, simulate
from . import verdict as V


@dataclass
class Scenario:
    name: str
    section: str
    system: str
    form: str
    controller: str
    q0: tuple
    qd0: tuple
    duration: float
    thesis_claim: str
    #: the law's gains and options for ``controllers.make`` (None: the thesis's gains)
    gains: object = None
    options: dict = field(default_factory=dict)
    goal: tuple = (0.0, 0.0)  # in the dimensional coordinates
    params: dict = field(default_factory=dict)
    note: str = ""
    make_plant: Callable | None = None
    family: str | None = None
    #: where MuJoCo is expected to contradict the thesis, why (a finding, not a failure)
    disagreement: str = ""

    def system_object(self) -> S.System:
        return S.get(self.system, **self.params)

    def make_controller(self, system: S.System):
        options = dict(self.options)
        if self.form == "morphed":
            options["family"] = self.family
        return controllers.make(self.controller, system, self.form, self.gains, **options)


def run(scenario: Scenario, *, engine: str = "mujoco") -> tuple[dict, Trajectory]:
    """Simulate ``scenario`` and judge it; returns (verdict, trajectory)."""
    system = scenario.system_object()
    plant = scenario.make_plant(system) if scenario.make_plant else None
    traj = simulate(system, form=scenario.form, engine=engine,
                    controller=scenario.make_controller(system), q0=scenario.q0,
                    qd0=scenario.qd0, duration=scenario.duration, plant=plant,
                    family=scenario.family,
                    sample=min(scenario.duration / 2000, 1e-2) if engine == "analytic" else None)
    return verdict(scenario, traj), traj


def verdict(scenario: Scenario, traj: Trajectory) -> dict:
    dim = traj.dimensional()
    t, q, u = dim.t, dim.q, dim.u
    complete = traj.t[-1] >= scenario.duration * (1 - 1e-9)
    settled = V.stabilized(t, q, scenario.goal, diverged=traj.diverged or not complete)
    claim_stable = scenario.thesis_claim == "stabilizes"
    return {"name": scenario.name, "section": scenario.section, "system": scenario.system,
            "form": scenario.form, "controller": traj.controller,
            "engine": traj.engine, "thesis_claim": scenario.thesis_claim,
            "stabilized": settled, "agrees_with_thesis": settled == claim_stable,
            "settling_time": V.settling_time(t, q, scenario.goal) if settled else None,
            "final_error": float(V.error_to_goal(q, scenario.goal)[-1]),
            "peak_input": float(np.max(np.abs(u))) if u.size else 0.0,
            "status": traj.status, "diverged_at": traj.diverged_at, "cause": traj.cause,
            "q0": list(scenario.q0), "qd0": list(scenario.qd0), "duration": scenario.duration,
            "explained_disagreement": scenario.disagreement,
            "passed": settled == claim_stable or bool(scenario.disagreement) and not settled,
            "note": scenario.note}


def table(results: list[dict]) -> str:
    """The verdicts as a plain-text table."""
    lines = [f"{'scenario':<36}{'thesis':<12}{'MuJoCo':<12}{'settle [s]':>11}"
             f"{'final err':>11}{'peak |u|':>10}  agrees"]
    for r in results:
        settle = "-" if r["settling_time"] is None else f"{r['settling_time']:.1f}"
        lines.append(f"{r['name']:<36}{r['thesis_claim']:<12}"
                     f"{'stabilizes' if r['stabilized'] else 'fails':<12}{settle:>11}"
                     f"{r['final_error']:>11.1e}{r['peak_input']:>10.3g}  "
                     f"{'yes' if r['agrees_with_thesis'] else 'no, explained' if r['passed'] else 'NO'}")
    for r in results:
        if r["explained_disagreement"]:
            lines.append(f"  {r['name']}: {r['explained_disagreement']}")
    return "\n".join(lines)
