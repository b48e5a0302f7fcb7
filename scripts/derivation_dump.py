"""Dump every registered system's derivation as sympy ``srepr``, to compare two checkouts.

python scripts/derivation_dump.py OUT.json [--chain N ...]

For each registered system (``morphval.systems.SYSTEMS``): its Lagrangian's M, C q', C, G,
B and damping; its dimensionless form (T, V, M, C q', G, B, damping) in its own
repeating variables; for each growth family the limit at every equilibrium (every field
of ``limit.Limit``); ``morphval derive --json``'s document (``summary.document``) of
each family; and, for a described system, its full form and its dimensionless form in
the morph coordinates (``mechanism.system.full_form``, ``analysis``). ``--chain N``
adds ``mechanism.examples.cart_chain(N)``'s document with L1 grown and its limits. Run
it with ``PYTHONPATH`` at each checkout and compare the two files: a speed-up of the
derivation must leave them equal (or prove each changed form equal, where it is no
registered system's).
"""
import argparse
import dataclasses
import json
import sys

import sympy as sp

from morphval import mechanism  # noqa: F401 - provides the described systems to systems.SYSTEMS
from morphval.mechanism import dimensions, limit, summary
from morphval.mechanism.derive import derive
from morphval.mechanism.examples import cart_chain
from morphval.mechanism.system import DescribedSystem, analysis, full_form, gravity_parameter
from morphval.systems import SYSTEMS


def s(x):
    return None if x is None else sp.srepr(x)


def lagrangian(lag) -> dict:
    return {"M": s(lag.mass_matrix), "Cqd": s(lag.bias - lag.gravity), "C": s(lag.coriolis_matrix),
            "G": s(lag.gravity), "B": s(lag.B), "D": s(lag.damping)}


def dimensionless(dim) -> dict:
    return {"repeating": list(dim.repeating), "groups": [s(g.expression) for g in dim.groups],
            "T": s(dim.T), "V": s(dim.V), **lagrangian(dim.lagrangian)}


def limit_fields(L) -> dict:
    out = {}
    for f in dataclasses.fields(L):
        v = getattr(L, f.name)
        if f.name == "dimensionless":
            out[f.name] = dimensionless(v)
        elif f.name == "family":
            out[f.name] = dataclasses.asdict(v)
        elif f.name == "conditions":
            out[f.name] = {k: dataclasses.asdict(c) for k, c in v.items()}
        elif f.name == "growth":
            out[f.name] = {str(k): s(x) for k, x in v.items()}
        else:
            out[f.name] = s(v) if isinstance(v, sp.Basic) else repr(v)
    return out


def system(cls) -> dict:
    name, lag, params, units, repeating, _, mech = summary._source(cls)
    out = {"lagrangian": lagrangian(lag),
           "dimensionless": dimensionless(dimensions.dimensionless(lag, params, units, repeating)),
           "families": {}}
    described = issubclass(cls, DescribedSystem)
    for fam in cls.families:
        family = limit.family_of(cls(), fam.name)
        limits = (limit.mechanism_limits(mech, family, repeating, cls.morph_star) if described
                  else limit.limits(lag, params, units, family, repeating, None,
                                    summary._thesis_signs(cls)))
        out["families"][fam.name] = {
            "limits": [limit_fields(L) for L in limits],
            "document": summary.document(cls, family=fam.name)}
    if not cls.families:
        out["document"] = summary.document(cls)
    if described:
        out["full_form"] = {k: s(v) for k, v in full_form(mech).items()}
        a = analysis(cls)
        out["analysis"] = {k: s(getattr(a, k)) for k in ("M", "C", "G", "B")}
        out["gravity_parameter"] = gravity_parameter(mech)
    return out


def chain(n: int) -> dict:
    mech = cart_chain(n)
    family = limit.Family.hold("L1")
    limits = list(limit.mechanism_limits(mech, family))
    return {"lagrangian": lagrangian(derive(mech)),
            "limits": [limit_fields(L) for L in limits],
            "document": summary.document(mech, grow="L1")}


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out")
    p.add_argument("--chain", type=int, nargs="*", default=[])
    p.add_argument("--only", nargs="*", help="only these registered systems")
    args = p.parse_args(argv)
    doc = {}
    for name, cls in SYSTEMS.items():
        if args.only is not None and name not in args.only:
            continue
        print(name, file=sys.stderr, flush=True)
        doc[name] = system(cls)
    for n in args.chain:
        print(f"cart_chain_{n}", file=sys.stderr, flush=True)
        doc[f"cart_chain_{n}"] = chain(n)
    with open(args.out, "w") as f:
        json.dump(doc, f, indent=1, sort_keys=True, default=str)


if __name__ == "__main__":
    main()
