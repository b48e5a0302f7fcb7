"""What ``morphval derive`` prints: a system's equations, groups and morph, derived.

``document(source, ...)`` takes a registered system (a thesis system with its
stated kinematics, or a described one), a ``Mechanism``, or an MJCF file read by
``from_mjcf.read``, and returns the JSON document of ``morphval derive --json``:

* ``parameters`` (name, unit) and the full-form M, C q', G, B (Lagrange, eq 2.2);
* ``repeating``, ``gamma`` and ``pi_groups`` (name, expression): Buckingham's
  groups of the dimension matrix (``dimensions``);
* with a growing length P (``grow``; a system's own by default) and a family
  (the system's, by name, or ``rules`` NAME -> expression with everything else
  held): the ``equilibria`` of the grown lever (``limit.limits``: each q* where
  V's most divergent part is stationary, with its morph, order and target);
  at the one the stated target is verified at (else the first, the lever
  against gravity): ``coordinates`` (what morphs into what), the ``limit``
  equations, its ``order``, the ``cart_masses``, the ``sufficient_conditions``
  of section 7.1; and the ``target``: a registered system's stated target
  held to every equilibrium's limit (``verify``: ``verified``, the ``star`` it
  is the limit at, else the first ``difference``), else the proposed
  ``limit.target_mechanism`` as a description (with its MJCF, which
  ``mechanism.mjcf`` builds from it).
"""
from __future__ import annotations

import dataclasses
import functools

from .. import cache
from ..errors import InputError
from ..systems.lagrange import tidy
from .description import Mechanism
from .limit import as_text
from .verify import star_text, star_words


def _source(source):
    """(name, Lagrangian, [(name, unit)], coordinate units, repeating, System class or None,
    Mechanism or None) of a System class or a Mechanism."""
    from . import dimensions, limit
    from .derive import derive
    from .system import DescribedSystem, gravity_parameter

    if isinstance(source, Mechanism):
        params = [(p.name, p.unit) for p in source.parameters]
        return (source.name, derive(source), params, limit.joint_units(source),
                None, None, source)
    cls = source
    params = dimensions.system_parameters(cls)
    if issubclass(cls, DescribedSystem):
        mech = cls.mechanism
        repeating = (cls.reference_length, cls.reference_mass, gravity_parameter(mech))
        return cls.name, cls.lagrangian(cls.Params.symbols()), params, \
            limit.joint_units(mech), repeating, cls, mech
    from ..output.figures import coordinate_units

    return (cls.name, cls.lagrangian(cls.Params.symbols()), params,
            coordinate_units(cls()), dimensions.system_repeating(cls), cls, None)


def _check_grow(grow: str, params) -> None:
    """``--grow`` names a length parameter (else InputError)."""
    from ..errors import choice
    from . import units

    choice("--grow", grow, [n for n, _ in params])
    unit = dict(params)[grow]
    if units.parse_unit(grow, unit).dimensionality != units.kind_dimension("length"):
        raise InputError("--grow", f"{grow} must be a length (epsilon = L_ref/{grow}), "
                         f"its unit is {unit}")


def _family(cls, grow: str | None, family: str | None, rules: dict | None):
    """(the growth family, whether it is the system's own): the system's (``family`` by
    name) when P is its growth parameter and no rules are given, else P grows under
    ``rules`` with everything else held."""
    from . import limit

    if cls is not None and cls.families and grow in (None, cls.growth_parameter) and not rules:
        return limit.family_of(cls(), family), True
    if grow is None:
        if family is not None:
            raise InputError("--family", "the system has no growth families; give --grow P "
                             "(and --rule NAME=EXPR) to grow one of its lengths")
        return None, False
    if family is not None and not rules:
        raise InputError("--family", f"names a system's own family; with --grow {grow} give "
                         "--rule NAME=EXPR instead (everything without a rule is held)")
    return limit.Family(family or ("rules" if rules else "fixed"), grow, dict(rules or {}),
                        doc=f"{grow} grows" + (", " + ", ".join(f"{k} = {v}" for k, v in
                                                                rules.items()) if rules else "")
                        + ", every other parameter held"), False


def _equilibria(cls, mech, lag, params, units, fam, repeating, own: bool, usual: bool):
    """(the limit at every equilibrium, the stated target's ``verify.Verdict`` or None):
    a system's stated target is held to them under its own family only (``usual``: in
    its own repeating variables, as every other command takes them)."""
    from . import limit, verify
    from .system import DescribedSystem, equilibria

    stated = own and cls.target is not None
    described = cls is not None and issubclass(cls, DescribedSystem)
    if stated and usual and described:
        verdict = equilibria(cls, fam.name)  # the one every other command uses
        return verdict.limits, verdict
    star = cls.morph_star if described else None
    limits = tuple(limit.mechanism_limits(mech, fam, repeating, star) if mech is not None else
                   limit.limits(lag, params, units, fam, repeating, None, _thesis_signs(cls)))
    return limits, verify.verify(cls(), fam.name, limits) if stated else None


def document(source, *, grow: str | None = None, family: str | None = None,
             rules: dict | None = None, repeating=None) -> dict:
    """The JSON document of ``morphval derive`` (module docstring), derived once for every
    process (``morphval.cache``, keyed by the source and the arguments): a thesis system's
    limits are derived nowhere else, and its document is asked for by ``derive``, the
    report's constants and the tests, seconds each."""
    return cache.stored("summary.document", (source, grow, family, rules, repeating),
                        functools.partial(_document, source, grow, family, rules, repeating))


def _document(source, grow, family, rules, repeating) -> dict:
    from . import dimensions

    name, lag, params, units, own, cls, mech = _source(source)
    repeating = tuple(repeating) if repeating else own
    usual = own is not None and repeating == tuple(own)
    if grow is not None:
        _check_grow(grow, params)
    fam, own_family = _family(cls, grow, family, rules)  # every argument checked before the algebra
    limits, verdict, lim = (), None, None
    if fam is not None:
        limits, verdict = _equilibria(cls, mech, lag, params, units, fam, repeating, own_family,
                                       usual)
        lim = verdict.limit if verdict is not None and verdict.verified else limits[0]
    dim = lim.dimensionless if lim else dimensions.dimensionless(lag, params, units, repeating)
    doc = {"system": name,
           "parameters": [{"name": n, "unit": u} for n, u in params],
           "coordinates_full": [{"name": str(q), "unit": u} for q, u in zip(lag.q, units)],
           "equations": {"M": as_text(lag.mass_matrix),
                         "Cqd": as_text((lag.bias - lag.gravity).applyfunc(tidy)),
                         "G": as_text(lag.gravity), "B": as_text(lag.B)},
           "repeating": list(dim.repeating), "gamma": as_text(dim.gamma),
           "pi_groups": [{"name": g.name, "expression": g.ratio} for g in dim.groups],
           "dimensionless": {"M": as_text(dim.mass_matrix), "Cqd": as_text(dim.coriolis),
                             "G": as_text(dim.gravity), "B": as_text(dim.input_matrix)},
           "coordinates": None, "order": None, "target": None, "sufficient_conditions": None,
           "equilibria": None}
    if lim is None:
        return doc
    summary = lim.asdict()
    targets = [_target(verdict, mech, L, d) for L, d in
               zip(limits, verdict.differences if verdict else [None] * len(limits))]
    doc.update(family=summary["family"], grow=fam.parameter,
               coordinates=summary["coordinates"], order=lim.order, limit=summary["equations"],
               inputs=summary["inputs"], cart_masses=summary["cart_masses"],
               sufficient_conditions=summary["conditions"], morphs=lim.morphs,
               target=_verdict(verdict) if verdict else targets[limits.index(lim)],
               equilibria=[{"star": star_text(L.star), "morphs": L.morphs, "order": L.order,
                            "target": t, "limit": L.asdict()["equations"]}
                           for L, t in zip(limits, targets)])
    return doc


def passed(doc: dict) -> bool:
    """Whether ``derive`` succeeded: the limit morphs and a stated target is verified."""
    return doc.get("morphs", True) and (doc["target"] or {}).get("verified") is not False


def _thesis_signs(cls) -> dict:
    """A thesis system's sense of rho: the sign of its scaling S (Tables 3.1-6.1)."""
    import numpy as np

    from ..systems.base import NUMPY

    S = cls.scaling_terms(cls().params, NUMPY)["S"]
    return {q: int(np.sign(s)) for q, s in zip(cls.coordinates, S)}


def _verdict(verdict) -> dict:
    """A stated target's verdict over every equilibrium (``verify.Verdict``)."""
    d = verdict.difference
    return {"name": verdict.target, "stated": True, "verified": verdict.verified,
            "star": star_text(verdict.star), "difference": d.asdict() if d else None}


def _target(verdict, mech, lim, difference):
    """The target at the equilibrium of ``lim``: the stated one's verdict there
    (``difference`` None where it is this limit), or the proposed target mechanism
    (or why there is none)."""
    from . import limit

    if verdict is not None:
        return {"name": verdict.target, "stated": True, "verified": difference is None,
                "star": star_text(lim.star) if difference is None else None,
                "difference": difference.asdict() if difference else None}
    none = {"stated": False, "verified": None, "star": star_text(lim.star), "difference": None}
    if mech is None or not lim.morphs:
        return {"name": None, **none, "reason": "no limit" if not lim.morphs else
                "a thesis system's own kinematics, not a description"}
    try:
        target = limit.target_mechanism(mech, lim)
    except InputError as exc:
        return {"name": None, **none, "reason": str(exc)}
    return {"name": target.name, **none, "description": describe(target)}


def describe(mech: Mechanism) -> dict:
    """A description as plain data (its parts' fields)."""
    def part(x):
        return {"type": type(x).__name__, **{k: v for k, v in dataclasses.asdict(x).items()}}
    return {"name": mech.name, "parameters": [part(p) for p in mech.parameters],
            "bodies": [part(b) for b in mech.bodies], "joints": [part(j) for j in mech.joints],
            "actuators": [part(a) for a in mech.actuators], "gravity": mech.gravity}


def text(doc: dict) -> str:
    """``morphval derive``'s table: groups, the morph and its verdicts."""
    lines = [f"{doc['system']}: {len(doc['parameters'])} parameters, "
             f"{len(doc['pi_groups'])} groups (repeating {', '.join(doc['repeating'])}; "
             f"gamma = {doc['gamma']})"]
    lines += [f"  {g['name']:<12} = {g['expression']}" for g in doc["pi_groups"]]
    lines.append("full form (M q'' + C q' + G = B u):")
    lines += [f"  {k} = {v}" for k, v in doc["equations"].items()]
    if doc["coordinates"] is None:
        lines.append("no growth parameter: give --grow P to find the morph")
        return "\n".join(lines)
    lines.append(f"as {doc['grow']} grows ({doc['family']['doc']}):")
    for c in doc["coordinates"]:
        what = (f"{c['original']} = {c['star']} + ({c['scale']}) {c['name']}" if c["star"] is not None
                else f"{c['original']} kept as {c['name']}")
        lines.append(f"  {what}")
    lines += [f"  lim {k} = {v}" for k, v in doc["limit"].items() if v is not None]
    for c in doc["cart_masses"]:
        lines.append(f"  cart mass (from {c['coordinate']}) = {c['mass']}  (ratio {c['ratio']})")
    lines.append(f"  order {doc['order']}; morphs: {doc['morphs']}")
    for k, c in doc["sufficient_conditions"].items():
        lines.append(f"  {k}: {'holds' if c['holds'] else 'FAILS'} ({c['reason']})")
    lines += _equilibria_text(doc)
    return "\n".join(lines)


def _equilibria_text(doc: dict) -> list:
    """The equilibria, each with its morph and target (its limit too where no target is
    stated), and the target's verdict."""
    stated = doc["target"]["stated"]
    lines = [f"  equilibria (q* where V's most divergent part is stationary): {len(doc['equilibria'])}"]
    for e in doc["equilibria"]:
        t = e["target"]
        head = (f"    {star_words(e['star'])}: "
                + (f"morphs, order {e['order']}" if e["morphs"] else "does not morph"))
        if stated:
            lines.append(head + (f"; the limit is {t['name']}" if t["verified"] else
                                 f"; not {t['name']}" + _why(t["difference"])))
            continue
        lines.append(head + (f"; proposed target {t['name']}" if t["name"] else
                             f"; no target ({t['reason']})"))
        lines += (["      (its limit is the one above)"] if e["limit"] == doc["limit"] else
                  [f"      lim {k} = {v}" for k, v in e["limit"].items() if v is not None])
    t = doc["target"]
    if not stated:
        lines.append(f"  target: {t['name'] or 'none'}" + (" (proposed)" if t["name"] else "")
                     + (f" - {t['reason']}" if t.get("reason") else ""))
    elif t["verified"]:
        lines.append(f"  target: {t['name']}, verified: the limit at {star_words(t['star'])}")
    else:
        lines.append(f"  target: {t['name']} NOT VERIFIED: the limit at no equilibrium"
                     + _why(t["difference"]))
    return lines


def _why(d: dict) -> str:
    """``: at q1* = pi, G[q2] is ... in the limit, ... in the target``."""
    if d["term"] == "conditions":
        return f": at {star_words(d['star'])} it does not morph ({d['entry']}: {d['limit']})"
    return (f": at {star_words(d['star'])}, {d['entry']} is {d['limit']} in the limit, "
            f"{d['target']} in the target")


def latex(doc: dict) -> str:
    """The full form and (where derived) the limit of a ``document``, as LaTeX."""
    import sympy as sp

    lines = []
    for k, v in doc["equations"].items():
        lines.append(f"{k} = {sp.latex(sp.Matrix(sp.sympify(v)))}")
    if doc.get("limit"):
        for k, v in doc["limit"].items():
            if v is not None:
                lines.append(rf"\lim {k} = {sp.latex(sp.Matrix(sp.sympify(v)))}")
    return "\n".join(lines)


__all__ = ["describe", "document", "latex", "passed", "text"]
