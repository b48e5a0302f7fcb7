"""A described mechanism as a ``System``: every form from its description.

``described(mechanism, ...)`` makes a System subclass whose

* full form is the derivation (``derive.derive``): M, the Christoffel C
  (``Lagrangian.coriolis_matrix``) plus the joints' damping D (so that C q' + G is what
  ``sim.plant`` reads as MuJoCo's bias less its passive force), G and B;
* dimensionless form is the automatic one (``dimensions.dimensionless``: the
  Buckingham groups ``pi_<p>`` of the repeating variables L_ref, m_ref, g;
  time t/gamma) in the coordinates the morph chooses (``limit``): a hinge
  whose lever grows is rho = (q - q*) / scale with scale = sign L_ref / P,
  every other coordinate its dimensionless self (an angle, or a length over
  L_ref). Lagrange's equation in those coordinates has rows that are the
  generalized forces on them, so the Scaling of ``systems.base`` is
  S = 1/scale, E = scale / (m_ref L_ref^2), s_u = factor / (input unit), with
  factor sign L_ref / P for an input on the grown hinge alone (the torque over
  its lever, a force along rho) and 1 otherwise;
* morphed form is its target's dimensionless form at ``target_params``: the
  target is a described system stated beside it (its cart mass ``m_c`` the
  limit's), held to the limit ``limit.limits`` derives at every equilibrium of
  the grown lever (``verify``); every form is taken about the q* it is the
  limit at (``equilibria``), so a hanging crane with its gantry target is
  morphed about the hanging lever without being told.

Everything symbolic is derived on first use and cached, so that defining the
classes (importing ``morphval.systems``) stays cheap; the derivations are also stored on
disk (``morphval.cache``), so that every later process reads them instead. ``as_system`` is the
plain case: no growth, no target.
"""
from __future__ import annotations

import functools
import sys
import types
from dataclasses import make_dataclass

import numpy as np

from .. import cache
from ..errors import InputError
from ..systems.base import Framing, GrowthFamily, Params, System, param, sympy_backend
from . import mjcf as mjcf_mod
from .description import WORLD, Hinge, Link, Mechanism, Slide

#: the name of a target's cart-mass parameter (one per morphed hinge)
CART_MASS = "m_c"


def params_class(mech: Mechanism, module: str = __name__, name: str | None = None) -> type[Params]:
    """The frozen Params dataclass of ``mech``'s parameters (``name``: its class name)."""
    fields = [(p.name, float, param(float(p.default), p.unit, p.doc or p.name,
                                    minimum=p.minimum, inclusive=p.inclusive))
              for p in mech.parameters]
    name = name or _camel(mech.name) + "Params"
    cls = make_dataclass(name, fields, bases=(Params,), frozen=True)
    cls.__doc__ = f"Parameters of the described mechanism {mech.name!r} (SI units)."
    cls.__module__ = module
    return cls


def _camel(name: str) -> str:
    return "".join(w.capitalize() for w in name.split("_"))


# ---- the symbolic work, once per mechanism ---------------------------------
def derivation(mech: Mechanism):
    """``derive.derive(mech)`` (cached there)."""
    from .derive import derive

    return derive(mech)


@functools.lru_cache(maxsize=None)
def full_form(mech: Mechanism) -> dict:
    """M, C (+ D), G, B of the derivation as sympy matrices in the parameter symbols (M, C
    and G derived once for every process: ``checks.derivation.StoredLagrangian``)."""
    from ..checks.derivation import stored

    lag = stored(derivation(mech))
    return {"M": lag.mass_matrix, "C": lag.coriolis_matrix + lag.damping, "G": lag.gravity, "B": lag.B}


def gravity_parameter(mech: Mechanism) -> str:
    """The parameter that is g (the mechanism's gravity, a parameter's name)."""
    g = mech.gravity
    if not (isinstance(g, str) and g in mech.symbols()):
        raise InputError(f"mechanism {mech.name!r}: gravity",
                         f"must name a parameter for the dimensional analysis, got {g!r}")
    return g


@functools.lru_cache(maxsize=None)
def analysis(cls) -> types.SimpleNamespace:
    """The dimensionless form of ``cls`` (a ``described`` class) in its morph coordinates:
    the groups, the coordinates (``limit.Coordinate``), the input factors and the
    matrices M_n, C_n (+ D_n), G_n, B_n in the groups' symbols (module docstring);
    derived once for every process (``morphval.cache``, keyed by the class's content)."""
    return cache.stored("mechanism.analysis", cls, functools.partial(_analysis, cls))


def _analysis(cls) -> types.SimpleNamespace:
    import sympy as sp

    from ..systems.lagrange import Lagrangian, coordinates
    from . import dimensions, limit

    mech = cls.mechanism
    repeating = (cls.reference_length, cls.reference_mass, gravity_parameter(mech))
    params = [(p.name, p.unit) for p in mech.parameters]
    if cls.families:  # the morph made the Lagrangian dimensionless on its way
        lim = _limit(cls, cls.families[0].name)
        dim, coords, factors = lim.dimensionless, lim.coordinates, lim.inputs
    else:
        lim = None
        dim = dimensions.dimensionless(derivation(mech), params, limit.joint_units(mech),
                                       repeating)
        coords = tuple(limit.Coordinate(n, str(q), None, 1, s)
                       for n, q, s in zip(dim.coordinates, dim.q, dim.coordinate_scales))
        factors = (sp.Integer(1),) * len(mech.actuators)
    eps = {limit.epsilon(): dim.reference["length"] / dim.symbols[cls.growth_parameter]} \
        if cls.families else {}
    rho, rho_d = coordinates(*cls.dimensionless_coordinates)
    swap, J = {}, []
    for c, qn, vn, r, v, unit in zip(coords, dim.q, dim.qd, rho, rho_d, dim.coordinate_scales):
        k = dim.to_groups(c.scale / unit)  # q_n = (q* + scale rho) / unit
        J.append(k)
        swap.update({qn: (0 if c.star is None else c.star) + k * r, vn: k * v})
    J = sp.diag(*J)
    B = J * dim.input_matrix * sp.diag(*[1 / dim.to_groups(f.xreplace(eps)) for f in factors])
    D = dim.lagrangian.damping
    lag = Lagrangian(rho, rho_d, dim.T.xreplace(swap), dim.V.xreplace(swap), B,
                     None if D is None else J * D.xreplace(swap) * J)
    C = lag.coriolis_matrix + (lag.damping if lag.damping is not None else sp.zeros(len(rho)))
    return types.SimpleNamespace(dim=dim, limit=lim, coordinates=coords, factors=factors, eps=eps,
                                 groups=dim.groups, M=lag.mass_matrix, C=C, G=lag.gravity, B=lag.B)


# ---- the System ------------------------------------------------------------
def _lazy_form(matrix, args: int):
    """A function (cls, p, *state, xp) of a lazily derived matrix: ``matrix(cls)`` gives it,
    the parameter (or group) symbols it is written in and the state's symbols; numpy by
    lambdify (once per class), sympy by substitution of the symbols and the state."""
    cache = {}

    def form(cls, p, *rest):
        *state, xp = rest
        if cls not in cache:
            import sympy as sp

            expr, syms, q = matrix(cls)
            cache[cls] = (expr, syms, q, sp.lambdify([syms] + q[:args], expr, "numpy"),
                          [str(s) for s in syms])
        expr, syms, q, numeric, names = cache[cls]
        if xp.name == "sympy":
            swap = {s: getattr(p, n) for s, n in zip(syms, names)}
            for symbols_, values in zip(q, state):
                swap.update(zip(symbols_, values))
            return expr.xreplace(swap)
        out = numeric([getattr(p, n) for n in names], *state)
        return np.broadcast_to(np.asarray(out, dtype=float), expr.shape)
    return form


def _full(key: str, args: int):
    def matrix(cls):
        lag = derivation(cls.mechanism)
        return full_form(cls.mechanism)[key], list(cls.mechanism.symbols().values()), \
            [list(lag.q), list(lag.qd)]
    return _lazy_form(matrix, args)


def _dimensionless(key: str, args: int):
    def matrix(cls):
        import sympy as sp

        a = analysis(cls)
        rho, rho_d = [sp.Symbol(n, real=True) for n in cls.dimensionless_coordinates], \
            [sp.Symbol(f"{n}_d", real=True) for n in cls.dimensionless_coordinates]
        return getattr(a, key), [g.symbol for g in a.groups], [rho, rho_d]
    return _lazy_form(matrix, args)


class _Bound:
    """A lazily derived form as a static method of each class that inherits it."""

    def __init__(self, form):
        self.form = form

    def __get__(self, obj, owner):
        return functools.partial(self.form, owner)


class DescribedSystem(System):
    """Base of the classes ``described`` makes (``mechanism`` set; module docstring)."""

    mechanism: Mechanism = None
    #: {coordinate: q*} fixing the morph's equilibrium (default: the one the stated
    #: target is verified at, ``equilibria``)
    morph_star: dict | None = None

    mass_matrix = _Bound(_full("M", 1))
    coriolis_matrix = _Bound(_full("C", 2))
    gravity = _Bound(_full("G", 1))
    input_matrix = _Bound(_full("B", 0))
    mass_matrix_n = _Bound(_dimensionless("M", 1))
    coriolis_matrix_n = _Bound(_dimensionless("C", 2))
    gravity_n = _Bound(_dimensionless("G", 1))
    input_matrix_n = _Bound(_dimensionless("B", 0))

    @classmethod
    def lagrangian(cls, p):
        """The derivation (``derive.derive``) in the parameter symbols ``p``, its terms
        derived once for every process (``checks.derivation.StoredLagrangian``)."""
        from ..checks.derivation import StoredLagrangian

        lag = derivation(cls.mechanism)
        swap = {s: getattr(p, n) for n, s in cls.mechanism.symbols().items()}
        return StoredLagrangian(lag.q, lag.qd, lag.T.xreplace(swap), lag.V.xreplace(swap),
                                lag.B.xreplace(swap),
                                None if lag.damping is None else lag.damping.xreplace(swap))

    def mjcf(self, variant: str = "joint"):
        """The PyMJCF model of the description at these parameters (``mechanism.mjcf``)."""
        self.check_variant(variant)
        return mjcf_mod.build(self.mechanism, self.params.asdict())

    # ---- dimensionless form ------------------------------------------------
    @classmethod
    def groups(cls, p, xp):
        """The automatic groups pi_<p> (``dimensions.pi_groups``) and gamma = sqrt(L_ref/g)."""
        a = analysis(cls)
        out = {g.name: _value(g.expression, cls, p, xp) for g in a.groups}
        out["gamma"] = _value(a.dim.gamma, cls, p, xp)
        return out

    @classmethod
    def scaling_terms(cls, p, xp):
        """S = 1/scale, q0 = q* (0 where kept), E = scale/(m_ref L_ref^2), s_u = factor/unit."""
        a = analysis(cls)
        m, L = (cls.mechanism.symbols()[n] for n in (cls.reference_mass, cls.reference_length))
        scales = [c.scale for c in a.coordinates]
        return dict(S=[_value(1 / s, cls, p, xp) for s in scales],
                    q0=[_value(0 if c.star is None else c.star, cls, p, xp) for c in a.coordinates],
                    E=[_value(s / (m * L ** 2), cls, p, xp) for s in scales],
                    s_u=[_value(f.xreplace(a.eps) / u, cls, p, xp)
                         for f, u in zip(a.factors, a.dim.input_units)])

    # ---- morphing ----------------------------------------------------------
    def morphed_group_names(self):
        return tuple(self.target.groups(self.target.Params.symbols(), sympy_backend()).keys() - {"gamma"})

    def morphed_groups(self, family=None):
        return self.target_system(family).dimensionless_groups()

    def equations(self, form="full", *, symbolic=False, family=None):
        """As ``System.equations``; the morphed form is the target's dimensionless form."""
        if form != "morphed":
            return super().equations(form, symbolic=symbolic, family=family)
        self.check_form(form)
        target = self.target_system(family) if not symbolic else self.target()
        e = target.equations("dimensionless", symbolic=symbolic)
        e.system, e.form = self.name, "morphed"
        return e

    def growth_substitution(self, family, k, epsilon) -> dict:
        """The groups under ``family`` from its rules (``limit``'s step 1), in ``k``'s symbols."""
        from . import limit

        a = analysis(type(self))
        growth = limit._growth(a.dim, limit.family_of(self, family))[0]
        renamed = _renamed(growth, _by_name(k))
        return {g: v.xreplace({limit.epsilon(): epsilon}) for g, v in renamed.items()}

    def morphed_values(self, k, family=None):
        """The target's cart-mass group pi_m_c is the limit's cart ratio (``limit.CartMass``)."""
        import sympy as sp

        lim = _limit(type(self), self.family(family))
        names = _by_name(k)
        return {sp.Symbol(f"pi_{CART_MASS}", real=True): _renamed(c.ratio, names)
                for c in lim.cart_masses[:1]}

    def target_params(self, family=None):
        """The target's parameters: those it shares by name, and the cart mass ``m_c`` the
        limit leaves (``limit.CartMass``) under ``family``, where the target has one (a ball
        and beam has none)."""
        values = self.params.asdict()
        names = self.target.Params.names()
        shared = {n: values[n] for n in names if n in values}
        lim = _limit(type(self), self.family(family))
        if lim.cart_masses and CART_MASS in names:
            mass = lim.cart_masses[0].mass
            symbols = self.mechanism.symbols()
            shared[CART_MASS] = float(mass.xreplace({symbols[n]: v for n, v in values.items()}))
        return self.target.Params(**shared)


def _limits(cls, family: str):
    """The limit at each equilibrium of the grown lever in turn (``limit.mechanism_limits``;
    at ``morph_star`` alone where the class fixes it), each derived once for every process
    (``morphval.cache``), so that ``_limit`` and ``equilibria`` share those they both need."""
    from . import limit

    repeating = (cls.reference_length, cls.reference_mass, gravity_parameter(cls.mechanism))
    for i, at in enumerate(limit.mechanism_limits_at(
            cls.mechanism, limit.family_of(cls(), family), repeating, cls.morph_star)):
        yield cache.stored("mechanism.limit_at", (cls, family, i), at)


@functools.lru_cache(maxsize=None)
def equilibria(cls, family: str):
    """The limit at every equilibrium and the stated target held to each (``verify``: a
    ``Verdict``; derived once for every process, ``morphval.cache``)."""
    from . import verify

    return cache.stored("mechanism.equilibria", (cls, family), lambda: verify.verify(
        cls(), family, tuple(_limits(cls, family))))


@functools.lru_cache(maxsize=None)
def _limit(cls, family: str):
    """The limit at the first equilibrium the stated target is verified at (the
    equilibria derived in turn, up to it): what every form, and so every command, uses;
    an InputError naming the nearest miss where the target is the limit at none (derived
    once for every process, ``morphval.cache``)."""
    return cache.stored("mechanism.limit", (cls, family), functools.partial(_verified, cls, family))


def _verified(cls, family: str):
    from . import verify

    system, seen, differences = cls(), [], []
    for lim in _limits(cls, family):
        d = verify.difference(system, family, lim)
        if d is None:
            return lim
        seen.append(lim)
        differences.append(d)
    verdict = verify.Verdict(cls.target.name, tuple(seen), tuple(differences))
    raise InputError(f"system {cls.name!r}: target {cls.target.name!r}",
                     f"is not the limit at any equilibrium under {family!r} "
                     f"({verdict.difference})")


def _by_name(k) -> dict:
    """Symbol name -> the symbol of the namespace ``k``."""
    return {n: v for n, v in vars(k).items()}


def _renamed(x, names: dict):
    """``x`` (an expression, or a dict of them) with every symbol replaced by the one of
    ``names`` that has its name (the checks' symbols carry other assumptions)."""
    if isinstance(x, dict):
        return {names.get(str(a), a): _renamed(b, names) for a, b in x.items()}
    return x.xreplace({s: names[str(s)] for s in x.free_symbols if str(s) in names})


def _value(expr, cls, p, xp):
    """A parameter expression at ``p``: numbers for numpy, substituted symbols for sympy."""
    import sympy as sp

    expr = sp.sympify(expr)
    swap = {s: getattr(p, n) for n, s in cls.mechanism.symbols().items() if s in expr.free_symbols}
    out = expr.xreplace(swap)
    return out if xp.name == "sympy" else float(out)


# ---- making the classes ----------------------------------------------------
def growth(name: str, parameter: str, doc: str, expected_order: int, rules=None, held=None):
    """A ``GrowthFamily`` of a described system, its ``grow`` from its rules
    (``limit.Family.grow``)."""
    from .limit import Family

    rule = Family(name, parameter, dict(rules or {}), dict(held or {}), doc)

    def grow(p, P):
        return type(p)(**rule.grow(p.asdict(), P))
    return GrowthFamily(name, doc, expected_order, grow, None, dict(rules or {}), dict(held or {}))


def _lever(mech: Mechanism, j, grown: str | None) -> bool:
    """Whether joint ``j`` is a lever of ``grown``: its link's length, or a joint's offset on
    it, grows with it (``limit.lever_point``)."""
    from .limit import lever_point

    return grown is not None and lever_point(mech, j, grown) is not None


def _framing(mech: Mechanism, grown: str | None) -> Framing:
    """The camera follows the mass centres (``<body>_com``, ``mechanism.mjcf``) of the bodies
    the grown lever carries (of every body when nothing grows), as the thesis arms' framing
    follows the bob, and keeps the fixed pivot in view where it is near; under a turntable
    the view turns with the arm and looks along it, and the hub, the far end of the arm, is
    not kept in view (the thesis rotary pendulum's framing: keeping it framed a 100 l1 arm's
    pendulum ~90 px off the centre its target's panel puts the cart's); so under a hinge
    about the vertical (a slewing jib). A spatial mechanism's load swings in two axes:
    the view is oblique (``Framing.spatial``) and nothing is drawn nearer."""
    from .description import Turntable

    levers = [j.child for j in mech.joints if _lever(mech, j, grown)]
    below, carried = set(levers), []
    for j in mech.joints:
        if j.parent in below:
            below.add(j.child)
            carried.append(j.child)
    names = carried or [b.name for b in mech.bodies]
    rotary = any(isinstance(j, Turntable) or _slewing(mech, j) for j in mech.joints)
    # the joint the carried bodies hang from (the lever's tip): the moving parts' extent
    # starts there (``output.camera.FILL``), and under a turntable the view turns with it
    tip = (("body", names[0]),)
    front = () if mech.spatial else tuple(f"{n}_com" for n in names) \
        + tuple(f"{n}_rod" for n in names if _has_rod(mech, n))
    return Framing(moving=tip + tuple(("geom", f"{n}_com") for n in names),
                   anchors=() if rotary else ((0.0, 0.0, 0.0),), rotary=rotary,
                   front=front, spatial=mech.spatial)


def _slewing(mech: Mechanism, j) -> bool:
    """Whether ``j`` is a hinge on the world about the vertical (a spatial turntable: a
    slewing jib, a rotary arm)."""
    axis = getattr(j, "axis", None)
    return j.parent == WORLD and isinstance(j, Hinge) and axis is not None \
        and all(mech.expression(a) == 0 for a in axis[:2])


def _has_rod(mech: Mechanism, name: str) -> bool:
    """Whether ``mechanism.mjcf`` draws body ``name`` a rod (a link of non-zero length)."""
    body = mech.body(name)
    return isinstance(body, Link) and mech.expression(body.length) != 0


def _dimensionless_names(mech: Mechanism, grown: str | None) -> tuple:
    """rho for the hinge whose link has the growing length (the morph's choice), rho for
    a cart's slide x, <name>_n for another slide; an angle keeps its name."""
    out = []
    for j in mech.joints:
        if _lever(mech, j, grown) or (isinstance(j, Slide) and j.coordinate == "x"):
            out.append("rho")
        elif isinstance(j, Slide) or getattr(j, "straight", False):
            out.append(f"{j.coordinate}_n")
        else:
            out.append(j.coordinate)
    return tuple(out)


def described(mech: Mechanism, *, name: str | None = None, title: str | None = None,
              section: str = "", reference_length: str | None = None,
              reference_mass: str | None = None, grow: str | None = None, families=(),
              target: type | None = None, target_signs=None, star=None, module: str | None = None,
              **attrs) -> type[System]:
    """A System subclass for ``mech`` (module docstring).

    ``reference_length``/``reference_mass``: the repeating variables (default: the last
    length and mass parameters); ``grow``: the growing length P, with ``families``
    (``growth``) and ``target`` (a ``described`` class with a cart mass ``m_c`` per
    morphed hinge) and ``target_signs`` (default all +1); ``star``: {coordinate: q*}
    fixing the equilibrium (default: the one the target is verified at);
    ``module``: the module the class belongs to (default: the caller's, so that a
    file given to ``systems.load_file`` registers it); ``attrs``: other System class
    attributes (``default_controller``, ``closed_loop_state``, ...).
    """
    from . import units

    if not isinstance(mech, Mechanism):
        raise InputError("mechanism", f"must be a Mechanism, got {mech!r}")
    module = module or sys._getframe(1).f_globals.get("__name__", __name__)
    kinds = {p.name: units.parse_unit(p.name, p.unit).dimensionality for p in mech.parameters}
    lengths = [n for n, d in kinds.items() if d == units.kind_dimension("length")]
    masses = [n for n, d in kinds.items() if d == units.kind_dimension("mass")]
    if grow is not None and (not families or target is None):
        raise InputError(f"mechanism {mech.name!r}", "a growing parameter needs families and a target")
    coords = _dimensionless_names(mech, grow)
    cls_name = _camel(name or mech.name)
    Params_ = params_class(mech, module, cls_name + "Params")
    attrs = dict(
        __doc__=f"The described mechanism {mech.name!r}: {mech.title or mech.name}.",
        __module__=module, __qualname__=cls_name, name=name or mech.name,
        title=title or mech.title or mech.name, section=section, Params=Params_,
        coordinates=mech.coordinates, dimensionless_coordinates=coords, inputs=mech.inputs,
        state_ranges=tuple(tuple(float(x) for x in j.range) for j in mech.joints),
        reference_length=reference_length or (lengths[-1] if lengths else ""),
        reference_mass=reference_mass or (masses[-1] if masses else ""),
        framing=_framing(mech, grow),
        mechanism=mech, growth_parameter=grow, families=tuple(families), target=target,
        target_signs=tuple(target_signs or (1,) * len(mech.joints)), morph_star=star, **attrs)
    cls = type(cls_name, (DescribedSystem,), attrs)
    cls.Params()  # the defaults must be a legal parameter set (ParameterError otherwise)
    return cls


def as_system(mech: Mechanism) -> type[System]:
    """``described(mech)`` with no growth: the full and dimensionless forms only."""
    return described(mech, module=__name__)


__all__ = ["CART_MASS", "DescribedSystem", "analysis", "as_system", "described", "equilibria",
           "growth", "params_class"]
