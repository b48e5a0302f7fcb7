"""A rollout that knows what it is: its system, form, clock and scaling.

A ``Trajectory`` holds samples (t, q, q', u) in the coordinates and clock of
its form (``systems.base.FORMS``): ``full``, the thesis's dimensional
coordinates in seconds; ``dimensionless``, the dimensionless ones in t/gamma;
``morphed``, the target's dimensionless coordinates in t/gamma. Behind every
form stands one dimensional system (``System.behind``: the target at the limit
for ``morphed``), whose scaling maps the samples back (``dimensional``), and a
morphing system's samples map into its target's coordinates (``in_target``),
so no caller ever rebuilds either.
"""
from __future__ import annotations

import csv
import dataclasses
import json
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, jsonable, output_file
from ..systems import System


@dataclass
class Trajectory:
    """A rollout in the coordinates of its form (see the module docstring)."""

    system: System
    form: str
    engine: str
    variant: str
    controller: str | None
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    u: np.ndarray
    status: str = "ok"
    diverged_at: float | None = None
    cause: str | None = None
    settings: dict = field(default_factory=dict)
    #: the growth family of a ``morphed`` run (which limit stands behind it)
    family: str | None = None
    #: each validity monitor of the run and its first failure time (None: held)
    monitors: dict = field(default_factory=dict)

    @property
    def diverged(self) -> bool:
        return self.status == "diverged"

    @property
    def ok(self) -> bool:
        """Neither diverged nor invalid."""
        return self.status == "ok"

    @property
    def coordinates(self) -> tuple:
        return self.system.form_coordinates(self.form)

    @property
    def inputs(self) -> tuple:
        return self.system.form_inputs(self.form)

    @property
    def params(self) -> dict:
        return self.system.params.asdict()

    @property
    def model_system(self) -> System:
        """The dimensional system whose coordinates stand behind this form."""
        return self.system.behind(self.form, self.family)

    @property
    def scaling(self):
        """The dimensionless map of ``model_system`` (None for a full-form run)."""
        return None if self.form == "full" else self.model_system.scaling()

    def _with(self, system: System, form: str, t, q, qd, u) -> "Trajectory":
        return dataclasses.replace(self, system=system, form=form, t=t, q=q, qd=qd, u=u,
                                   family=None)

    def dimensional(self) -> "Trajectory":
        """The same run in the full form of ``model_system``: seconds, metres, radians."""
        if self.form == "full":
            return self
        sc = self.scaling
        q, qd = sc.state_back(self.q, self.qd)
        return self._with(self.model_system, "full", self.t * sc.gamma, q, qd,
                          sc.input_back(self.u))

    def in_target(self) -> "Trajectory":
        """The same run in the target's dimensionless coordinates and t/gamma."""
        if self.form == "morphed":
            return self._with(self.model_system, "dimensionless", self.t, self.q, self.qd, self.u)
        if self.system.target is None:
            raise InputError("form", f"{self.system.name} does not morph: it has no target")
        run = self
        if self.form == "full":
            sc = self.system.scaling()
            q, qd = sc.state(self.q, self.qd)
            run = self._with(self.system, "dimensionless", self.t / sc.gamma, q, qd,
                             sc.input(self.u))
        q, qd = self.system.to_target(run.q, run.qd)
        return self._with(self.system.target_system(self.family), "dimensionless", run.t, q, qd,
                          run.u)

    def asdict(self) -> dict:
        """The document of ``morphval simulate --json`` (the README's keys, and more)."""
        return {"system": self.system.name, "form": self.form, "engine": self.engine,
                "variant": self.variant, "controller": self.controller, "params": self.params,
                "coordinates": list(self.coordinates), "inputs": list(self.inputs),
                "settings": self.settings, "t": self.t.tolist(), "q": self.q.tolist(),
                "qd": self.qd.tolist(), "u": self.u.tolist(), "status": self.status,
                "diverged_at": self.diverged_at, "cause": self.cause,
                "monitors": self.monitors}

    def save(self, path: str) -> None:
        """CSV (one row per sample, named columns) or NPZ, by the file's suffix."""
        path = output_file("trajectory file", path, (".csv", ".npz"))
        if path.lower().endswith(".npz"):
            np.savez(path, t=self.t, q=self.q, qd=self.qd, u=self.u,
                     meta=json.dumps(jsonable({k: v for k, v in self.asdict().items()
                                               if k not in ("t", "q", "qd", "u")})))
            return
        header = (["t"] + list(self.coordinates) + [c + "_dot" for c in self.coordinates]
                  + list(self.inputs))
        with open(path, "w", newline="") as f:
            f.write(f"# {self.system.name} {self.form} {self.engine} {self.variant} "
                    f"controller={self.controller} status={self.status} cause={self.cause}\n")
            writer = csv.writer(f)
            writer.writerow(header)
            for row in np.column_stack([self.t, self.q, self.qd, self.u]):
                writer.writerow([f"{v:.17g}" for v in row])
