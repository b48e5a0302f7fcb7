"""A described mechanism as a ``System`` subclass: the full form from its derivation.

``as_system(mechanism)`` builds a Params dataclass from the parameters
(``systems.base.param``, as ``planar_arm.arm_params``) and a System whose
``mass_matrix``, ``coriolis_matrix`` (Christoffel form, ``derive.coriolis``, plus
the joints' damping D, so that C q' + G is what ``sim.plant`` reads as MuJoCo's
bias less its passive force),
``gravity`` and ``input_matrix`` are the derived expressions: lambdified for
the numpy backend, substituted for the sympy one. ``lagrangian`` is the
derivation itself and ``mjcf`` the model of ``mechanism.mjcf``. The
dimensionless and morphed forms are not derived (``check_dimensionless``
says so), and the class is not registered: ``morphval.systems.register`` it.
"""
from __future__ import annotations

from dataclasses import make_dataclass

import numpy as np

from ..systems.base import Framing, ParameterError, Params, System, param
from ..systems.lagrange import Lagrangian
from . import mjcf as mjcf_mod
from . import units
from .derive import coriolis, derive
from .description import Mechanism


def params_class(mech: Mechanism) -> type[Params]:
    """The frozen Params dataclass of ``mech``'s parameters."""
    fields = [(p.name, float, param(float(p.default), p.unit, p.doc or p.name,
                                    minimum=p.minimum, inclusive=p.inclusive))
              for p in mech.parameters]
    name = "".join(w.capitalize() for w in mech.name.split("_")) + "Params"
    cls = make_dataclass(name, fields, bases=(Params,), frozen=True)
    cls.__doc__ = f"Parameters of the described mechanism {mech.name!r} (SI units)."
    cls.__module__ = __name__
    return cls


class DescribedSystem(System):
    """Base of the classes ``as_system`` makes (``mechanism`` and ``derivation`` set)."""

    mechanism: Mechanism = None
    derivation: Lagrangian = None

    def check_dimensionless(self):
        raise ParameterError("form", f"the dimensionless form of the described mechanism "
                             f"{self.name!r} is not derived yet; only the full form exists")

    def mjcf(self, variant: str = "joint"):
        """The PyMJCF model of the description at these parameters (``mechanism.mjcf``)."""
        self.check_variant(variant)
        return mjcf_mod.build(self.mechanism, self.params.asdict())


def _form(expr, symbols: list, args: list):
    """A function (p, *state, xp) of a derived Matrix: numpy via lambdify, sympy by
    substitution of the parameter symbols and the state."""
    import sympy as sp

    names = [str(s) for s in symbols]
    numeric = sp.lambdify([symbols] + args, expr, "numpy")
    shape = expr.shape

    def form(p, *rest):
        *state, xp = rest
        if xp.name == "sympy":
            swap = {s: getattr(p, n) for s, n in zip(symbols, names)}
            for syms, values in zip(args, state):
                swap.update(zip(syms, values))
            return expr.xreplace(swap)
        out = numeric([getattr(p, n) for n in names], *state)
        return np.broadcast_to(np.asarray(out, dtype=float), shape)
    return staticmethod(form)


def as_system(mech: Mechanism) -> type[System]:
    """A System subclass for ``mech``: full-form equations derived by Lagrange, the model
    generated from the same description (module docstring)."""
    if not isinstance(mech, Mechanism):
        from ..errors import InputError

        raise InputError("mechanism", f"must be a Mechanism, got {mech!r}")
    lag = derive(mech)
    symbols = list(mech.symbols().values())
    q, qd = lag.q, lag.qd
    metre = units.kind_dimension("length")
    lengths = [p.name for p in mech.parameters
               if units.parse_unit(p.name, p.unit).dimensionality == metre]

    def lagrangian(p):
        """The derivation (``derive.derive``) in the parameter symbols ``p``."""
        swap = {s: getattr(p, str(s)) for s in symbols}
        return Lagrangian(q, qd, lag.T.xreplace(swap), lag.V.xreplace(swap), lag.B.xreplace(swap))

    attrs = dict(
        __doc__=f"The described mechanism {mech.name!r}: {mech.title or mech.name}.",
        __module__=__name__, name=mech.name, title=mech.title or mech.name, section="",
        Params=params_class(mech), coordinates=mech.coordinates, inputs=mech.inputs,
        state_ranges=tuple(tuple(float(x) for x in j.range) for j in mech.joints),
        reference_length=lengths[0] if lengths else "",
        framing=Framing(moving=tuple(("body", b.name) for b in mech.bodies),
                        anchors=((0.0, 0.0, 0.0),)),
        mechanism=mech, derivation=lag, lagrangian=staticmethod(lagrangian),
        mass_matrix=_form(lag.mass_matrix, symbols, [q]),
        coriolis_matrix=_form(coriolis(lag) + lag.damping, symbols, [q, qd]),
        gravity=_form(lag.gravity, symbols, [q]),
        input_matrix=_form(lag.B, symbols, []))
    cls = type("".join(w.capitalize() for w in mech.name.split("_")), (DescribedSystem,), attrs)
    cls.Params()  # the defaults must be a legal parameter set (ParameterError otherwise)
    return cls


__all__ = ["DescribedSystem", "as_system", "params_class"]
