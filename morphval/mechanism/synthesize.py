"""The inverse morph: which small mechanisms become a given target as one of their lengths grows.

The thesis morphs four originals by hand (the ball and arc, the rotary pendulum, the
pendubot, the two-link arm: sections 3.3, 4.3, 5.1.4, 6.4); ``limit`` derives the morph
of any description at every equilibrium and ``verify`` holds a stated target to those
limits. ``synthesize(target)`` turns the question around: it enumerates small
mechanisms and lists those whose limit *is* the target.

1. **Enumeration** (``variants``): up to ``bodies`` bodies, each a ``rod`` (a massless
   ``Link`` of length L_i with its mass m_i at the tip, as the thesis's pendulums) on a
   ``Hinge`` or a ``Turntable``, or a ``mass`` (a ``PointMass`` m_i) on a ``Slide``;
   for a target with a rolling ball (``ball_beam``) also a ``disk`` (a ``Link`` of
   length 0, its mass centre on its hinge, inertia I_i: a beam or an arc turning about
   its centre) and a ``ball`` (radius r_i, inertia I_i) on a ``Roll`` along a straight
   track or a circular one of radius R_i (on top, or in a bowl). Each body hangs from
   the world or from an earlier body (a tree, connected through its bodies); a kept
   hinge's coordinate is zero along or against its parent's axis (up or down from the
   world or a mass, in a turntable's plane). Each variant is made once per sense of
   each joint (a hinge or turntable counterclockwise or clockwise, a slide along +d or
   -d): the mirror image of a mechanism, and a coordinate of the other sign.
2. **Deduplication** (``canonical``): the senses are dropped, since a mirror image has
   the same Lagrangian with coordinates of the other sign and the match allows those
   signs; bodies and parameters are named by their place in the tree (m1, L1, ...),
   children sorted, so a renaming gives the same key. Only distinct mechanisms are
   derived; candidates are then deduplicated once more by configuration (the
   direction every body points in at the equilibrium, up to a mirror image), so
   that two coordinate conventions of one configuration count once.
3. **Derivation** (``_derive``): for every length P of a mechanism (every other
   length a possible reference), ``limit.mechanism_limits`` with P growing and
   everything else held (``Family.hold``) with every admissible joint actuated;
   each nonempty subset of those actuators is one mechanism of the enumeration (the
   limit's columns of B are independent: ``limit``'s step 3). A limit is compared
   with the target where its shape fits (the same number of coordinates and inputs,
   one morphed hinge, and every entry of M, C q', G, B zero where the target's is and
   depending on the same coordinates; ``_shape``).
4. **Match** (``_matches``): the target's description (``examples``: the one that
   ``restates`` it) with its parameters renamed to the mechanism's of the same unit,
   or set to 0 where the target allows 0 (``H``, ``l_beam``), and its cart mass
   ``m_c`` left to the limit (``system.CART_MASS``), is held to the limit at every
   equilibrium by ``verify.difference`` in the renamed target's repeating variables,
   for every choice of coordinate signs: "the limit is the target up to coordinate
   signs and a cart mass", symbolically, row by row.
5. **MuJoCo** (``_verify``): each candidate becomes a described System
   (``system.described`` with its target, signs and equilibrium), checked by
   ``checks.crosscheck.check_system`` (M, bias, B against MuJoCo) and by an open-loop
   growth study (``studies.study.run_point`` at ``morph.default_values``), whose fitted
   order must match the derived one within ``study.ORDER_TOLERANCE``.

Both the derivation and the MuJoCo checks run on ``workers`` processes
(``studies.pool``) with a progress bar (``morphval.progress``); the document is written
atomically (``studies.store``), so an interrupted run leaves nothing half written.
"""
from __future__ import annotations

import dataclasses
import itertools
import os
from dataclasses import dataclass

from ..errors import InputError, choice, integer

#: the most bodies an enumeration takes (3 bodies: 219 derivations for the cart-pole, nine
#: times the 2 bodies' 25)
MAX_BODIES = 3
DEFAULT_BODIES = 2
#: the random states per parameter set of a candidate's cross-check (two sets: the
#: defaults and one random): enough to see a wrong term, cheap for many candidates
CROSSCHECK_STATES = 20
#: the kinds of body (``Part.kind``)
_KINDS = ("rod", "mass", "disk", "ball")
#: the family every candidate grows under: P grows, every other parameter held
FAMILY = "fixed"
#: defaults of body i's parameters (the thesis's sizes): mass, length, inertia
_MASS, _LENGTH, _INERTIA = (1.0, 0.5, 0.25), (1.0, 0.5, 0.25), (0.05, 0.02, 0.01)
#: a ball's radius and a circular track's radius [m]
_BALL_RADIUS, _TRACK_RADIUS = 0.015, 0.5


@dataclass(frozen=True)
class Part:
    """One body and the joint that carries it: ``kind`` (one of _KINDS), ``joint``
    (``hinge``, ``slide``, ``turntable``, ``roll``), ``parent`` (0 the world, i the
    i-th body), ``option`` (a kept hinge's zero, a slide's axis, a roll's track), and
    ``sense`` (+1 or -1: the mirror image, the coordinate's sign)."""

    kind: str
    joint: str
    parent: int
    option: str
    sense: int = 1


# ---- 1. enumeration -----------------------------------------------------------------
def _parent_class(parts, parent: int) -> str:
    """What a joint hangs from: ``world``, ``plane`` (a turntable's arm), or the body's kind."""
    if parent == 0:
        return "world"
    p = parts[parent - 1]
    return "plane" if p.joint == "turntable" else p.kind


#: per parent class, the (kind, joint, options) that may hang from it; a slide's
#: options are axes (its sense mirrors it), a hinge's the coordinate's zero
_CHILDREN = {
    "world": (("rod", "hinge", ("down", "up")), ("mass", "slide", ("horizontal", "vertical")),
              ("rod", "turntable", ("",))),
    "rod": (("rod", "hinge", ("along", "against")), ("mass", "slide", ("along", "across"))),
    "mass": (("rod", "hinge", ("down", "up")), ("mass", "slide", ("horizontal", "vertical"))),
    "plane": (("rod", "hinge", ("up", "down")), ("mass", "slide", ("horizontal", "vertical"))),
    "disk": (),
    "ball": (),
}
#: rolling: a disk on the world's hinge (its track along its axis: horizontal or
#: vertical at zero), and a ball rolling on a track of the world, a disk, a rod or a mass
_ROLLING = {"world": (("disk", "hinge", ("horizontal", "vertical")),)}
TRACKS = ("straight", "straight_under", "arc_top", "bowl")
_ROLL_PARENTS = ("world", "disk", "rod", "mass")


def _choices(parts, parent: int, rolling: bool):
    """The (kind, joint, option) a new body may take on ``parent``."""
    cls = _parent_class(parts, parent)
    out = list(_CHILDREN[cls]) + (list(_ROLLING.get(cls, ())) if rolling else [])
    if rolling and cls in _ROLL_PARENTS:
        out.append(("ball", "roll", TRACKS))
    for kind, joint, options in out:
        for option in options:
            if (joint == "slide" and cls == "mass"
                    and _ACROSS[option] == _ACROSS[parts[parent - 1].option]):
                continue  # two parallel slides: one motion, M singular
            if joint == "turntable" and any(p.joint == "turntable" for p in parts):
                continue
            yield kind, joint, option


def _senses(joint: str, option: str):
    """A joint's senses: both where it has one (a roll along a straight track has none:
    its mirror image is the coordinate's sign on the same track)."""
    return (1,) if joint == "roll" and option.startswith("straight") else (1, -1)


def variants(bodies: int, rolling: bool = False):
    """Every description (as a tuple of ``Part``) of 1 to ``bodies`` bodies, connected
    through its bodies (the first on the world, every later one on an earlier body), each
    joint in both senses (module docstring, step 1). A ball (rolling) is a leaf, and last."""
    def grow(parts):
        yield parts
        if len(parts) == bodies or (parts and parts[-1].kind == "ball"):
            return
        parents = [0] if not parts else range(1, len(parts) + 1)
        for parent in parents:
            for kind, joint, option in _choices(parts, parent, rolling):
                for sense in _senses(joint, option):
                    yield from grow(parts + (Part(kind, joint, parent, option, sense),))
    for parts in grow(()):
        if parts:
            yield parts


def canonical(parts) -> tuple:
    """A description's key up to mirror images and renamings (module docstring, step 2):
    senses dropped, each body's subtree written from its children's keys, sorted."""
    def subtree(i: int):
        p = parts[i - 1]
        children = sorted(subtree(j) for j in range(1, len(parts) + 1) if parts[j - 1].parent == i)
        return (p.kind, p.joint, p.option, tuple(children))
    return tuple(sorted(subtree(i) for i in range(1, len(parts) + 1) if parts[i - 1].parent == 0))


def distinct(bodies: int, rolling: bool = False) -> tuple[int, list]:
    """(the number of variants, one description per ``canonical`` key, senses +1)."""
    seen, count = {}, 0
    for parts in variants(bodies, rolling):
        count += 1
        key = canonical(parts)
        if key not in seen and all(p.sense == 1 for p in parts):
            seen[key] = parts
    return count, list(seen.values())


# ---- the description of a variant ----------------------------------------------------
def _parameters(parts):
    from .description import Parameter

    out = []
    for i, p in enumerate(parts, 1):
        k = min(i, len(_MASS)) - 1
        if p.kind == "ball":
            m = _MASS[k]
            out += [Parameter(f"m{i}", "kg", m, doc=f"mass of ball {i}"),
                    Parameter(f"r{i}", "m", _BALL_RADIUS, doc=f"radius of ball {i}"),
                    Parameter(f"I{i}", "kg m^2", 0.4 * m * _BALL_RADIUS ** 2,
                              doc=f"centroidal inertia of ball {i}")]
            if p.option in ("arc_top", "bowl"):
                out.append(Parameter(f"R{i}", "m", _TRACK_RADIUS,
                                     doc=f"radius of ball {i}'s track"))
            continue
        out.append(Parameter(f"m{i}", "kg", _MASS[k], doc=f"mass of body {i}"))
        if p.kind == "rod":
            out.append(Parameter(f"L{i}", "m", _LENGTH[k], doc=f"length of rod {i}"))
        elif p.kind == "disk":
            out.append(Parameter(f"I{i}", "kg m^2", _INERTIA[k],
                                 doc=f"inertia of disk {i} about its hinge"))
    return tuple(out) + (Parameter("g", "m/s^2", 9.81, doc="acceleration of gravity"),)


def _body(i: int, p: Part):
    from .description import Link, PointMass

    if p.kind == "rod":
        return Link(f"b{i}", length=f"L{i}", mass=f"m{i}", com=f"L{i}")
    if p.kind == "mass":
        return PointMass(f"b{i}", mass=f"m{i}")
    return Link(f"b{i}", length=0, mass=f"m{i}", com=0, inertia=f"I{i}",
                drawn="disk" if p.kind == "disk" else "rod")


#: a hinge's zero (from its parent's axis) per option; a slide's direction per axis
_ZERO = {"down": "down", "up": "up", "along": 0.0, "against": "pi", "horizontal": 0.0,
         "vertical": "up"}
#: whether a slide's axis is across its parent's axis (two slides on one axis are one)
_ACROSS = {"horizontal": False, "along": False, "vertical": True, "across": True}
_AXIS = {"horizontal": (0.0, "pi"), "vertical": ("up", "down"), "along": (0.0, "pi"),
         "across": ("pi/2", "-pi/2")}


def _joint(i: int, p: Part, parts):
    from .description import WORLD, Hinge, Roll, Slide, Turntable

    q, parent, child = f"q{i}", WORLD if p.parent == 0 else f"b{p.parent}", f"b{i}"
    sense = "ccw" if p.sense > 0 else "cw"
    if p.joint == "turntable":
        return Turntable(q, parent, child, sense=sense)
    if p.joint == "hinge":
        zero = _ZERO[p.option]
        if p.sense < 0 and zero in (0.0, "pi") and _parent_class(parts, p.parent) == "world":
            zero = "pi" if zero == 0.0 else 0.0  # the mirror image of a horizontal disk
        return Hinge(q, parent, child, zero=zero, sense=sense)
    if p.joint == "slide":
        return Slide(q, parent, child, direction=_AXIS[p.option][0 if p.sense > 0 else 1])
    straight = p.option.startswith("straight")
    side = "inside" if p.option in ("straight_under", "bowl") else "outside"
    if straight:
        return Roll(q, parent, child, radius=f"r{i}", side=side)
    return Roll(q, parent, child, radius=f"r{i}", track=f"R{i}", side=side,
                zero="down" if p.option == "bowl" else "up", sense="cw" if p.sense > 0 else "ccw",
                range=(-1.5, 1.5))


def mechanism(parts, actuated=None, name: str = "synthesized", gears=None):
    """The ``Mechanism`` of a variant, the joints ``actuated`` (indices; default every
    admissible one: all but a roll) each driven by its own input u_i, of ``gears``
    (+1 or -1 each, default +1: an input in its coordinate's sense or against it)."""
    from .description import Actuator, Mechanism

    joints = tuple(_joint(i, p, parts) for i, p in enumerate(parts, 1))
    admissible = [i for i, p in enumerate(parts, 1) if p.joint != "roll"]
    actuated = admissible if actuated is None else list(actuated)
    gears = [1] * len(actuated) if gears is None else list(gears)
    return Mechanism(name, _parameters(parts), tuple(_body(i, p) for i, p in enumerate(parts, 1)),
                     joints, tuple(Actuator(f"u{i}", f"q{i}", gear=float(k))
                                   for i, k in zip(actuated, gears)))


def words(parts, actuated=(), gears=None) -> str:
    """``1: rod on turntable (driven); 2: rod on hinge of 1 (up)``: a variant in words (an
    input of gear -1 is ``driven reversed``)."""
    reversed_ = {i for i, k in zip(actuated, gears or ()) if k < 0}
    out = []
    for i, p in enumerate(parts, 1):
        where = "" if p.parent == 0 else f" of {p.parent}"
        driven = ("driven reversed" if i in reversed_ else "driven") if i in actuated else ""
        notes = ", ".join(n for n in (p.option, driven) if n)
        out.append(f"{i}: {p.kind} on {p.joint}{where}" + (f" ({notes})" if notes else ""))
    return "; ".join(out)


# ---- targets ----------------------------------------------------------------------
def targets() -> dict:
    """Registered target name -> its description (the example that ``restates`` it, or a
    described system's own), for every system some system morphs to."""
    from ..systems import SYSTEMS
    from . import examples
    from .system import DescribedSystem

    restated = {m.restates: m for m in examples.EXAMPLES.values() if m.restates}
    out = {}
    for cls in SYSTEMS.values():
        t = cls.target
        if t is None or t.name in out:
            continue
        if issubclass(t, DescribedSystem):
            out[t.name] = (t.mechanism, t.reference_length, t.reference_mass)
        elif t.name in restated:
            out[t.name] = (restated[t.name], t.reference_length, t.reference_mass)
    return out


def _rolls(mech) -> bool:
    from .description import Roll

    return any(isinstance(j, Roll) for j in mech.joints)


# ---- 3. derivation ---------------------------------------------------------------------
def _lengths(mech) -> list[str]:
    return [p.name for p in mech.parameters if p.unit == "m"]


def _masses(mech) -> list[str]:
    return [p.name for p in mech.parameters if p.unit == "kg"]


def _shape(M, Cqd, G, B, q, qd) -> tuple:
    """Per entry of M, C q', G, B: None where zero, else the indices of the coordinates
    and rates it depends on (an infinite entry is "inf")."""
    import sympy as sp

    state = list(q) + list(qd)

    def entry(x):
        x = sp.sympify(x)
        if x == 0:
            return None
        if x.has(sp.oo, -sp.oo, sp.zoo):
            return "inf"
        return tuple(k for k, s in enumerate(state) if s in x.free_symbols)
    return tuple(tuple(entry(x) for x in sp.Matrix(m)) for m in (M, Cqd, G, B))


def _target_shape(tmech, reference_length, reference_mass):
    """The shape of the target's dimensionless equations (``system.analysis``)."""
    import sympy as sp

    from ..systems.lagrange import coordinates
    from .system import analysis, described

    cls = described(tmech, name=f"{tmech.name}_shape", reference_length=reference_length,
                    reference_mass=reference_mass)
    a = analysis(cls)
    q, qd = coordinates(*cls.dimensionless_coordinates)
    return _shape(a.M, a.C * sp.Matrix(qd), a.G, a.B, q, qd)


def _admissible(mech) -> list[int]:
    return [int(a.joint[1:]) for a in mech.actuators]


def _subsets(items):
    return [c for r in range(1, len(items) + 1) for c in itertools.combinations(items, r)]


def _renamings(tmech, mech, grows: str):
    """Every map of the target's parameters (but its cart mass and g) to the mechanism's
    of the same unit (never the growing one), one to one, or to 0 where the target allows
    0 (a parameter with no lower bound or an inclusive one)."""
    from .system import CART_MASS

    ours = {}
    for p in mech.parameters:
        if p.name not in (grows, "g"):
            ours.setdefault(p.unit, []).append(p.name)
    theirs = [p for p in tmech.parameters if p.name not in (CART_MASS, "g")]
    options = []
    for p in theirs:
        names = list(ours.get(p.unit, []))
        zero = p.minimum is None or (p.inclusive and p.minimum == 0)
        options.append(names + ([0] if zero else []))
    for combo in itertools.product(*options):
        named = [c for c in combo if c != 0]
        if len(named) == len(set(named)):
            yield {p.name: c for p, c in zip(theirs, combo)}


def renamed(tmech, mech, renaming: dict):
    """The target's description in the mechanism's parameters (``renaming``: target
    name -> mechanism name or 0), its cart mass kept as ``m_c``."""
    import sympy as sp

    from .description import Mechanism
    from .limit import _VALUE_FIELDS

    symbols = tmech.symbols()
    ours = {p.name: p for p in mech.parameters}
    swap = {symbols[k]: (sp.Symbol(v) if isinstance(v, str) else sp.Integer(0))
            for k, v in renaming.items()}

    def value(v):
        if isinstance(v, (tuple, list)):
            return tuple(value(x) for x in v)
        e = tmech.expression(v).xreplace(swap)
        return sp.sstr(e) if e.free_symbols else float(e)

    def part(x):
        fields = [f for f in _VALUE_FIELDS + ("radius", "surface", "track")
                  if getattr(x, f, None) is not None and not (f == "track" and x.straight)]
        return dataclasses.replace(x, **{f: value(getattr(x, f)) for f in fields})
    params = tuple(ours[renaming[p.name]] if p.name in renaming else p for p in tmech.parameters
                   if not (p.name in renaming and renaming[p.name] == 0))
    return Mechanism(f"{tmech.name}_as_{mech.name}", params, tuple(part(b) for b in tmech.bodies),
                     tuple(part(j) for j in tmech.joints), tuple(part(a) for a in tmech.actuators),
                     tmech.gravity)


def _classes(tmech, tref, mech, grows, renaming, signs, star, order, name):
    """(the candidate's described System class, its target's) for a match."""
    from .system import described, growth

    target = renamed(tmech, mech, renaming)
    L, m = renaming[tref[0]], renaming[tref[1]]
    T = described(target, name=f"{name}_target", reference_length=L, reference_mass=m)
    C = described(mech, name=name, reference_length=L, reference_mass=m, grow=grows,
                  families=(growth(FAMILY, grows, f"{grows} grows, every other parameter held",
                                   order),),
                  target=T, target_signs=signs, star=star)
    return C, T


def _matches(job) -> dict:
    """Derive one mechanism with one growing length (module docstring, steps 3-4): per
    actuator subset whose limit's shape fits the target's, at each equilibrium, the first
    renaming and coordinate signs at which the limit is the target."""
    from . import limit as lim_mod

    target, parts, grows = job
    tmech, tL, tm = targets()[target]
    mech = mechanism(parts)
    admissible = _admissible(mech)
    subsets = _subsets(admissible)
    renamings = list(_renamings(tmech, mech, grows))
    out = {"job": job, "subsets": len(subsets), "matches": []}
    if not renamings:  # the target's reference length or mass has no counterpart
        return out
    family = lim_mod.Family.hold(grows, FAMILY)
    shape = _target_shape(tmech, tL, tm)
    ref = (renamings[0][tL], renamings[0][tm], "g")
    try:
        limits = tuple(lim_mod.mechanism_limits(mech, family, ref))
        for cols in subsets:
            keep = [admissible.index(c) for c in cols]
            fitting = [i for i, L in enumerate(limits) if L.morphs and len(L.star) == 1
                       and _shape(L.mass_matrix, L.coriolis, L.gravity, L.input_matrix[:, keep],
                                  L.q, L.qd) == shape]
            if fitting:  # every joint driven: the limits derived above serve again
                known = {ref[:2]: limits} if list(cols) == admissible else {}
                out["matches"] += _verified(tmech, (tL, tm), mechanism(parts, cols), grows,
                                            family, renamings, fitting, cols, known)
    except InputError as exc:  # the morph cannot be derived here (said, and counted)
        out["refused"] = str(exc)
    return out


def _verified(tmech, tref, mech, grows, family, renamings, fitting, cols, known) -> list:
    """For each equilibrium index of ``fitting``, the first renaming and signs at which
    ``verify.difference`` finds no difference between the limit and the renamed target
    (``known``: the limits already derived, by reference length and mass)."""
    from . import limit as lim_mod

    limits, found = dict(known), []
    for i in fitting:
        for renaming in renamings:
            ref = (renaming[tref[0]], renaming[tref[1]])
            if ref not in limits:
                limits[ref] = tuple(lim_mod.mechanism_limits(mech, family, (*ref, "g")))
            L = limits[ref][i]
            match = next((s for s in itertools.product((1, -1), repeat=len(L.q))
                          if _is_target(tmech, tref, mech, grows, renaming, s, L, cols)), None)
            if match is not None:
                found.append(_match(tmech, L, renaming, tref, match, cols))
                break
    return found


def _gears(signs, cols) -> list:
    """Each input in the sense of its coordinate in the target's: a coordinate whose sign
    flips carries its input's with it (a torque on theta is one on -theta, reversed)."""
    return [signs[c - 1] for c in cols]


def _is_target(tmech, tref, mech, grows, renaming, signs, L, cols) -> bool:
    """Whether ``L`` (the limit of ``mech``, every gear +1) is the renamed target in the
    coordinates of ``signs``, each input geared as its coordinate (``_gears``)."""
    import sympy as sp

    from . import verify

    gears = _gears(signs, cols)
    geared = _geared(mech, gears)
    L = dataclasses.replace(L, input_matrix=L.input_matrix * sp.diag(*gears))
    C, _ = _classes(tmech, tref, geared, grows, renaming, signs, L.star, L.order or 1, "probe")
    return verify.difference(C(), FAMILY, L) is None


def _geared(mech, gears):
    """``mech`` with its actuators' gears ``gears``."""
    return dataclasses.replace(mech, actuators=tuple(
        dataclasses.replace(a, gear=float(k)) for a, k in zip(mech.actuators, gears)))


def _match(tmech, L, renaming, tref, signs, cols) -> dict:
    """A match as plain data (it crosses processes)."""
    import sympy as sp

    cart = L.cart_masses[0].mass if L.cart_masses and _has_cart(tmech) else None
    m_ref = sp.Symbol(renaming[tref[1]], positive=True)
    return {"actuated": list(cols), "gears": _gears(signs, cols), "renaming": renaming,
            "signs": list(signs),
            "star": {q: sp.sstr(s) for q, s in L.star.items()}, "order": L.order,
            "cart_mass": None if cart is None else sp.sstr(cart),
            "cart_mass_ratio": None if cart is None else sp.sstr(sp.simplify(cart / m_ref))}


def _has_cart(tmech) -> bool:
    from .system import CART_MASS

    return CART_MASS in tmech.symbols()


# ---- 2. a candidate's configuration (its second deduplication) ----------------------
def configuration(parts, star: dict) -> tuple:
    """The configuration at the equilibrium (the grown joint at q*, every other at 0): the
    description's key (``canonical``) with each hinge's zero replaced by the direction its
    body then points in, in quarter turns from +X in the plane it swings in, the lesser
    of it and its mirror image's. Two coordinate conventions of one configuration (link
    1 from down at q1* = pi, or from up at 0) have one key."""
    import sympy as sp

    mech = mechanism(parts)
    angle, turns = {0: sp.Integer(0)}, []
    for i, (p, j) in enumerate(zip(parts, mech.joints), 1):
        base = sp.Integer(0) if _parent_class(parts, p.parent) == "plane" else angle[p.parent]
        angle[i] = base
        if p.joint == "hinge":
            q = sp.sympify(star.get(j.coordinate, 0))
            angle[i] = base + mech.expression(j.zero) + (q if j.sense == "ccw" else -q)
        turns.append(int(round(float(angle[i] / (sp.pi / 2)))) % 4)

    def key(turn):
        return canonical(tuple(dataclasses.replace(p, option=str(turn(t))) if p.joint == "hinge"
                               else p for p, t in zip(parts, turns)))
    return min(key(lambda t: t), key(lambda t: (2 - t) % 4))


# ---- 5. MuJoCo --------------------------------------------------------------------------
def _candidate_name(target: str, k: int) -> str:
    return f"synth_{target}_{k}"


def _verify(job) -> dict:
    """A candidate in MuJoCo (module docstring, step 5): the cross-check and the
    open-loop study's fitted order against the derived one. The candidate and its target
    join the registry (the checks look systems up by name) for the checks only, so that
    nothing after them (a cross-check of every system in this process) meets them."""
    from ..systems import SYSTEMS, register

    target, name, parts, grows, match = job
    tmech, tL, tm = targets()[target]
    mech = mechanism(parts, match["actuated"], name, match["gears"])
    star = {q: _sympy(s) for q, s in match["star"].items()}
    C, _ = _classes(tmech, (tL, tm), mech, grows, match["renaming"], tuple(match["signs"]), star,
                    match["order"], name)
    register(C)
    try:
        return _mujoco(C, name, match["order"])
    except InputError as exc:  # a model or a study that cannot be made: not verified, said
        return {"crosscheck": {"passed": False, "reason": str(exc)}, "study_order": None,
                "study_order_reason": str(exc), "study_values": [], "study_errors": [],
                "study_passed": False, "verified": False}
    finally:
        for cls in (C, C.target):
            dict.pop(SYSTEMS, cls.name, None)


def _mujoco(C, name: str, order: int) -> dict:
    """The cross-check and the open-loop study of the registered candidate ``C``."""
    from ..checks import crosscheck, morph
    from ..studies import study

    check = crosscheck.check_system(name, states=CROSSCHECK_STATES, n_random=1).asdict()
    base = C()
    values = tuple(morph.default_values(base))
    q0, qd0 = study.default_state(name)
    spec = study.StudySpec(name, FAMILY, values, q0, qd0, closed_loop=False)
    points = [study.run_point(spec, v) for v in values]
    good = [p for p in points if p["open_loop_error"]]
    fit = morph.fit_order([p["value"] for p in good], [p["open_loop_error"] for p in good])
    passed = morph.order_passed(fit.order, order, study.ORDER_TOLERANCE)
    return {"crosscheck": check, "study_order": fit.order, "study_order_reason": fit.reason,
            "study_values": [float(v) for v in values],
            "study_errors": [p["open_loop_error"] for p in points],
            "study_passed": passed, "verified": bool(check["passed"] and passed)}


def _sympy(text: str):
    import sympy as sp

    return sp.sympify(text)


# ---- the whole run ------------------------------------------------------------------------
def check(target, bodies, workers) -> tuple[str, int, int]:
    """The arguments, checked before any work (``errors.InputError``)."""
    known = targets()
    if not isinstance(target, str) or target not in known:
        choice("target", target, sorted(known))
    bodies = integer("bodies", bodies, lo=1, hi=MAX_BODIES)
    cores = os.cpu_count() or 1
    workers = min(2, cores) if workers is None else integer("workers", workers, lo=1, hi=cores)
    return target, bodies, workers


def jobs(target: str, bodies: int) -> tuple[int, list]:
    """(the number of variants, the derivation jobs: (target, description, growing
    length) for every distinct description and each of its lengths)."""
    tmech = targets()[target][0]
    count, parts_list = distinct(bodies, rolling=_rolls(tmech))
    out = []
    for parts in parts_list:
        mech = mechanism(parts)
        if not mech.actuators:
            continue  # nothing to drive (a ball alone on a fixed track)
        out += [(target, parts, P) for P in _lengths(mech)]
    return count, out


def synthesize(target: str, *, bodies: int = DEFAULT_BODIES, workers: int | None = None,
               out: str | None = None, progress=None, restrict=None, mujoco: bool = True) -> dict:
    """The JSON document of ``morphval synthesize`` (module docstring). ``restrict``: a
    function of a description (a tuple of ``Part``) and its growing length that keeps
    them, for a smaller enumeration, and ``mujoco=False`` lists the candidates without
    their MuJoCo checks (``verified``, ``crosscheck``, ``study_order`` null): the tests'
    quick runs; ``out``: a folder that receives ``synthesize_<target>.json``
    (written atomically); ``progress``: called with one line per candidate."""
    import time

    from .. import progress as bars
    from ..errors import output_dir
    from ..studies import pool, store

    target, bodies, workers = check(target, bodies, workers)
    if out is not None:
        out = output_dir("out", out)
    start = time.perf_counter()
    variant_count, todo = jobs(target, bodies)
    if restrict is not None:
        todo = [j for j in todo if restrict(j[1], j[2])]
    results = []
    with bars.bar(total=len(todo), desc=f"synthesize {target}", unit="mechanism") as bar:
        def derived(job, result):
            results.append(result)
            bar.update(1)
        pool.map_jobs(_matches, todo, workers, derived)
    found, enumerated = _candidates(target, results), sum(r["subsets"] for r in results)
    derive_s = time.perf_counter() - start
    checked = {}
    with bars.bar(total=len(found), desc="MuJoCo", unit="candidate") as bar:
        def verified(job, result):
            checked[job[1]] = result
            bar.update(1)
            if progress:
                progress(f"  {job[1]}: {'verified' if result['verified'] else 'NOT verified'}")
        pool.map_jobs(_verify, [(target, c["name"], c["parts"], c["grows"], c["match"])
                                for c in found] if mujoco else [], workers, verified)
    unchecked = {"crosscheck": None, "study_order": None, "verified": None}
    doc = {"target": target, "bodies": bodies, "variants": variant_count,
           "distinct": len(todo) and len({canonical(j[1]) for j in todo}),
           "enumerated": enumerated, "workers": workers,
           "candidates": [_entry(c, checked.get(c["name"], unchecked)) for c in found],
           "refused": [{"words": words(r["job"][1]), "grows": r["job"][2], "reason": r["refused"]}
                       for r in results if "refused" in r],
           "derive_seconds": derive_s, "seconds": time.perf_counter() - start}
    if out is not None:
        os.makedirs(out, exist_ok=True)
        store.write_json_atomic(os.path.join(out, f"synthesize_{target}.json"), doc)
    return doc


def _candidates(target: str, results) -> list:
    """Every match, one per configuration (step 2), in the enumeration's order, named."""
    seen, out = set(), []
    for r in sorted(results, key=lambda r: _order(r["job"])):
        _, parts, grows = r["job"]
        for m in r["matches"]:
            key = (configuration(parts, m["star"]), grows, tuple(m["actuated"]))
            if key in seen:
                continue
            seen.add(key)
            out.append({"name": _candidate_name(target, len(out) + 1), "parts": parts,
                        "grows": grows, "match": m})
    return out


def _order(job):
    _, parts, grows = job
    return (len(parts), [dataclasses.astuple(p) for p in parts], grows)


def _entry(c: dict, checked: dict) -> dict:
    """One candidate of the document."""
    from .summary import describe

    m = c["match"]
    mech = mechanism(c["parts"], m["actuated"], c["name"], m["gears"])
    return {"name": c["name"], "description": describe(mech),
            "words": words(c["parts"], m["actuated"], m["gears"]), "grows": c["grows"],
            "parts": [dataclasses.asdict(p) for p in c["parts"]], "actuated": m["actuated"],
            "order": m["order"], "cart_mass": m["cart_mass"],
            "cart_mass_ratio": m["cart_mass_ratio"], "star": m["star"],
            "target_signs": m["signs"], "gears": m["gears"],
            "renaming": {k: (v if isinstance(v, str) else 0) for k, v in m["renaming"].items()},
            **checked}


def passed(doc: dict) -> bool:
    """Whether the run found a candidate and every candidate is verified in MuJoCo."""
    return bool(doc["candidates"]) and all(c["verified"] for c in doc["candidates"])


def text(doc: dict) -> str:
    """``morphval synthesize``'s table."""
    lines = [f"synthesize {doc['target']}: up to {doc['bodies']} bodies, {doc['variants']} "
             f"variants, {doc['distinct']} distinct up to mirror images and renamings, "
             f"{doc['enumerated']} mechanisms with their inputs and growing length derived "
             f"in {doc['seconds']:.0f} s on {doc['workers']} workers"]
    if doc["refused"]:
        lines.append(f"{len(doc['refused'])} whose morph cannot be derived (the reasons are in "
                     "the JSON's refused)")
    if not doc["candidates"]:
        lines.append(f"no candidate: no enumerated mechanism's limit is {doc['target']} "
                     "up to coordinate signs and a cart mass")
        return "\n".join(lines)
    lines.append(f"{'name':<22}{'grows':<7}{'q*':<10}{'order':>6}{'cart/m_ref':>12}"
                 f"{'crosscheck':>12}{'study order':>13}  verified  mechanism")
    for c in doc["candidates"]:
        star = ", ".join(f"{q}={s}" for q, s in c["star"].items())
        study_order = "-" if c["study_order"] is None else f"{c['study_order']:.3f}"
        check = "-" if c["crosscheck"] is None else "pass" if c["crosscheck"]["passed"] else "FAIL"
        verified = {None: "-", True: "yes", False: "NO"}[c["verified"]]
        lines.append(f"{c['name']:<22}{c['grows']:<7}{star:<10}{c['order']!s:>6}"
                     f"{c['cart_mass_ratio'] or '-':>12}{check:>12}{study_order:>13}"
                     f"  {verified:<8}  {c['words']}")
    return "\n".join(lines)


__all__ = ["DEFAULT_BODIES", "MAX_BODIES", "Part", "TRACKS", "canonical", "configuration",
           "distinct", "jobs", "mechanism", "passed", "renamed", "synthesize", "targets", "text",
           "variants", "words"]
