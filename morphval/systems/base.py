"""What every system shares: parameters, the forms of M q'' + C q' + G = B u.

Every system is a Lagrangian mechanical system written, as in the thesis (eq
3.1.21), as

    M(q) q'' + C(q, q') q' + G(q) = B u,

with q the generalized coordinates, u the inputs and B the input map. A system
module writes its equations once, as functions of a parameter object ``p`` and
a math backend ``xp`` (numpy, or sympy for the symbolic checks), so the very
code that runs the simulations is what the symbolic derivation verifies.

Three forms of the equations exist (``FORMS``):

``full``          dimensional, the thesis's M, C, G of chapters 3-6;
``dimensionless`` in the dimensionless groups k1..k9 with coordinates rho and
                  derivatives with respect to dimensionless time t/gamma;
``morphed``       the limit of the dimensionless form as the growth parameter
                  (R or L1) grows without bound; only for systems that morph.

A dimensional state maps to a dimensionless one through an affine map per
coordinate, ``qn = S (q - q0)``, ``qn' = gamma S q'``, ``qn'' = gamma**2 S q''``,
``u_n = s_u u``, and the dimensionless equations are the dimensional ones with
each row multiplied by ``E gamma**2`` (the thesis's "divide the first equation
by ..."): M_n = E M S^-1, C_n qn' = gamma E C S^-1 qn', G_n = gamma^2 E G and
B_n u_n = gamma^2 E B u. ``Scaling`` holds S, q0, s_u, E and gamma.
"""
from __future__ import annotations

import dataclasses
import math
import numbers
import types
from dataclasses import dataclass, field, fields
from typing import Callable

import numpy as np

from ..errors import InputError, choice, vector

FORMS = ("full", "dimensionless", "morphed")
#: every nonzero parameter's magnitude in SI units: below 1e-9, products such as
#: m L^2 leave the range in which MuJoCo compiles (mjMINVAL = 1e-15); above 1e15
#: (a uniform rod 1e6 m long has I1 ~ 1e12 kg m^2) squares head for overflow
PARAM_MAGNITUDE = (1e-9, 1e15)
#: states and inputs given to ``Equations.accelerations``: beyond this the squared
#: rates overflow the equations' products into inf (1e12 squared is far from it)
STATE_MAGNITUDE = 1e12
_SUFFIX = {"full": "", "dimensionless": "_n", "morphed": "_m"}


class ParameterError(InputError):
    """An impossible parameter value; the message names it and its allowed range."""

    def __init__(self, name: str, message: str):
        super().__init__(f"parameter {name}", message)
        self.name = name

    def __reduce__(self):
        return type(self), (self.name, self.message)


# --------------------------------------------------------------------------
# Math backends: the equations are written once against one of these.
NUMPY = types.SimpleNamespace(
    name="numpy", sin=np.sin, cos=np.cos, sqrt=np.sqrt, pi=np.pi,
    matrix=lambda rows: np.array(rows, dtype=float),
    vector=lambda rows: np.array(rows, dtype=float).reshape(-1),
)


#: Python floats (one state at a time, as the analytic engine's right-hand side evaluates
#: it): math in place of numpy, matrices as nested lists (``Equations.scalar``)
MATH = types.SimpleNamespace(
    name="math", sin=math.sin, cos=math.cos, sqrt=math.sqrt, pi=math.pi,
    matrix=lambda rows: rows, vector=lambda rows: [r[0] if isinstance(r, list) else r for r in rows],
)


#: numpy on N states at once (``Equations.stacked``): each coordinate an array of N
#: values, matrices as nested lists of arrays and constants, stacked afterwards
STACKED = types.SimpleNamespace(
    name="stacked", sin=np.sin, cos=np.cos, sqrt=np.sqrt, pi=np.pi,
    matrix=MATH.matrix, vector=MATH.vector,
)


def sympy_backend():
    """The sympy namespace the equations accept in place of numpy."""
    import sympy as sp

    return types.SimpleNamespace(
        name="sympy", sin=sp.sin, cos=sp.cos, sqrt=sp.sqrt, pi=sp.pi,
        matrix=sp.Matrix, vector=sp.Matrix,
    )


# --------------------------------------------------------------------------
# Parameters
def param(default: float, unit: str, doc: str, *, minimum: float | None = None,
          inclusive: bool = False, sample: tuple[float, float] | None = None):
    """A parameter field with its unit, meaning and lower bound.

    ``minimum`` is the smallest legal value (exclusive unless ``inclusive``);
    ``sample`` is the range random parameter sets draw from (default: the
    default value times a log-uniform factor in [1/2, 2]).
    """
    meta = {"unit": unit, "doc": doc, "minimum": minimum,
            "inclusive": inclusive, "sample": sample}
    return field(default=default, metadata=meta)


def _parameter_float(name: str, value) -> float:
    """A parameter's value as a float: a real number (not a bool), within float range."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ParameterError(name, f"must be a number, got {value!r}")
    try:
        return float(value)
    except OverflowError:
        raise ParameterError(name, f"must be of magnitude at most {PARAM_MAGNITUDE[1]:g}, got "
                             f"an integer of {len(str(abs(int(value))))} digits") from None


@dataclass(frozen=True)
class Params:
    """Base of the per-system parameter dataclasses (SI units, thesis names)."""

    def __post_init__(self):
        for f in fields(self):   # floats first: ``derive`` computes with them
            value = getattr(self, f.name)
            if value is not None:
                object.__setattr__(self, f.name, _parameter_float(f.name, value))
        self.derive()
        for f in fields(self):
            value = _parameter_float(f.name, getattr(self, f.name))
            if not math.isfinite(value):
                raise ParameterError(f.name, f"must be finite, got {value}")
            unit = f.metadata["unit"]
            lo = f.metadata.get("minimum")
            if lo is not None:
                bad = value < lo if f.metadata["inclusive"] else value <= lo
                if bad:
                    op = ">=" if f.metadata["inclusive"] else ">"
                    raise ParameterError(f.name, f"must be {op} {lo:g} {unit}, got {value:g}")
            if value != 0 and not PARAM_MAGNITUDE[0] <= abs(value) <= PARAM_MAGNITUDE[1]:
                raise ParameterError(
                    f.name, f"must be 0 or of magnitude in [{PARAM_MAGNITUDE[0]:g}, "
                    f"{PARAM_MAGNITUDE[1]:g}] {unit}, got {value:g}")
            object.__setattr__(self, f.name, value)
        self.check()

    def derive(self) -> None:
        """Fill fields left as None from others (e.g. Lc2 = L2)."""

    def check(self) -> None:
        """Cross-parameter physical constraints; raise ParameterError."""

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    @classmethod
    def describe(cls) -> dict[str, dict]:
        """Name -> unit, meaning, default: for the CLI and the README."""
        return {f.name: {"unit": f.metadata["unit"], "doc": f.metadata["doc"],
                         "default": f.default} for f in fields(cls)}

    @classmethod
    def symbols(cls):
        """A namespace of positive (or real, where negatives are legal) sympy symbols."""
        import sympy as sp

        ns = {}
        for f in fields(cls):
            lo = f.metadata.get("minimum")
            positive = lo is not None and lo >= 0 and not f.metadata["inclusive"]
            ns[f.name] = sp.Symbol(f.name, positive=True) if positive else sp.Symbol(f.name, real=True)
        return types.SimpleNamespace(**ns)

    def replace(self, **values):
        unknown = set(values) - set(self.names())
        if unknown:
            name = sorted(unknown)[0]
            raise ParameterError(name, f"unknown; known: {', '.join(self.names())}")
        return dataclasses.replace(self, **values)

    def asdict(self) -> dict[str, float]:
        return dataclasses.asdict(self)

    @classmethod
    def sample(cls, rng: np.random.Generator, tries: int = 1000, **fixed):
        """A random valid parameter set (rejection sampling around the defaults)."""
        for _ in range(tries):
            values = {}
            for f in fields(cls):
                if f.name in fixed:
                    values[f.name] = fixed[f.name]
                elif f.default is None:
                    continue  # derived from the others
                elif f.metadata["sample"] is not None:
                    values[f.name] = rng.uniform(*f.metadata["sample"])
                else:
                    values[f.name] = f.default * math.exp(rng.uniform(-math.log(2), math.log(2)))
            try:
                return cls(**values)
            except ParameterError:
                continue
        raise RuntimeError(f"no valid {cls.__name__} found in {tries} draws")


# --------------------------------------------------------------------------
@dataclass(frozen=True)
class Scaling:
    """The affine map between a dimensional and a dimensionless state.

    qn = S (q - q0), qn' = gamma S q', u_n = s_u u; rows of the equations are
    multiplied by E gamma**2 (see the module docstring).
    """

    S: np.ndarray
    q0: np.ndarray
    s_u: np.ndarray
    E: np.ndarray
    gamma: float

    def state(self, q, qd):
        q, qd = np.asarray(q, float), np.asarray(qd, float)
        return self.S * (q - self.q0), self.gamma * self.S * qd

    def state_back(self, qn, qnd):
        qn, qnd = np.asarray(qn, float), np.asarray(qnd, float)
        return qn / self.S + self.q0, qnd / (self.gamma * self.S)

    def acceleration(self, qdd):
        return self.gamma ** 2 * self.S * np.asarray(qdd, float)

    def acceleration_back(self, qndd):
        return np.asarray(qndd, float) / (self.gamma ** 2 * self.S)

    def input(self, u):
        return self.s_u * np.asarray(u, float)

    def input_back(self, un):
        return np.asarray(un, float) / self.s_u


@dataclass
class Equations:
    """One form of one system's equations of motion, bound to its parameters.

    With the numpy backend, matrices are numpy arrays; with sympy, Matrices.
    Sign convention (eq 3.1.21): M(q) q'' + C(q, q') q' + G(q) = B u.
    """

    system: str
    form: str
    coordinates: tuple[str, ...]
    p: object
    xp: types.SimpleNamespace
    _mass: object
    _coriolis: object
    _gravity: object
    _input: object

    def mass_matrix(self, q):
        return self.xp.matrix(self._mass(self.p, q, self.xp))

    def coriolis_matrix(self, q, qd):
        return self.xp.matrix(self._coriolis(self.p, q, qd, self.xp))

    def gravity(self, q):
        return self.xp.vector(self._gravity(self.p, q, self.xp))

    def input_matrix(self):
        return self.xp.matrix(self._input(self.p, self.xp))

    def bias(self, q, qd):
        """C(q, q') q' + G(q): what MuJoCo calls qfrc_bias."""
        qd_vec = self.xp.vector(list(qd))
        return self.coriolis_matrix(q, qd) @ qd_vec + self.gravity(q)

    def accelerations(self, q, qd, u):
        """Forward dynamics q'' = M^-1 (B u - C q' - G); q, q' of n and u of m finite
        numbers of magnitude at most STATE_MAGNITUDE (checked; the rollouts call
        ``accelerations_of`` unchecked)."""
        if self.xp.name == "sympy":
            rhs = self.input_matrix() @ self.xp.vector(list(u)) - self.bias(q, qd)
            return self.mass_matrix(q).LUsolve(rhs)
        n = len(self.coordinates)
        m = np.shape(self._input(self.p, NUMPY))[1]
        q = vector("q", q, n, limit=STATE_MAGNITUDE)
        with np.errstate(all="ignore"):
            try:
                qdd = self.accelerations_of(q, vector("qd", qd, n, limit=STATE_MAGNITUDE),
                                            vector("u", u, m, limit=STATE_MAGNITUDE))
            except (np.linalg.LinAlgError, ArithmeticError, ValueError) as exc:
                qdd, why = None, str(exc)
            else:
                why = "a non-finite acceleration"
        if qdd is None or not np.all(np.isfinite(qdd)):
            raise InputError(f"parameters of {self.system}", f"M(q) is singular or the "
                             f"equations overflow at q = {q.tolist()} ({why}): the model is "
                             f"degenerate at {self._parameters()}")
        return qdd

    def _parameters(self) -> str:
        """The parameters (or groups) the equations hold, for a message."""
        values = vars(self.p) if isinstance(self.p, types.SimpleNamespace) else self.p.asdict()
        return ", ".join(f"{k} = {float(v):.3g}" for k, v in values.items())

    def scalar(self):
        """``accelerations_of`` on lists of floats, returning a list: the equations on the
        ``MATH`` backend and M solved by elimination (a fraction of numpy's cost on these
        small systems), or None where the equations are not written against the backend
        (a described system's are lambdified numpy)."""
        n, p = len(self.coordinates), self.p
        if isinstance(p, types.SimpleNamespace):
            p = types.SimpleNamespace(**{k: float(v) for k, v in vars(p).items()})
        if not isinstance(self._mass(p, [0.1] * n, MATH), list):
            return None
        B = [[float(x) for x in row] for row in self._input(p, MATH)]
        mass, coriolis, gravity = self._mass, self._coriolis, self._gravity

        def accelerations(q, qd, u):
            C, G = coriolis(p, q, qd, MATH), MATH.vector(gravity(p, q, MATH))
            rhs = [sum(b * x for b, x in zip(Bi, u)) - sum(c * v for c, v in zip(Ci, qd)) - g
                   for Bi, Ci, g in zip(B, C, G)]
            return _solve(mass(p, q, MATH), rhs)
        return accelerations

    def accelerations_of(self, q, qd, u):
        """``accelerations`` without the argument checks (numpy arrays of the right shape)."""
        rhs = self.input_matrix() @ u - self.bias(q, qd)
        return np.linalg.solve(self.mass_matrix(q), rhs)

    def stacked(self) -> "Stacked":
        """These equations on N states at once: (N, n) arrays in, stacked arrays out."""
        return Stacked(self)


class Stacked:
    """An ``Equations`` evaluated on N states at once, q and q' as (N, n) arrays: M as
    (N, n, n), C q', G and q'' as (N, n). Equations written against the backends run once
    on the ``STACKED`` backend; others (a described system's lambdified numpy) run per
    state and are stacked."""

    def __init__(self, e: Equations):
        self.e = e
        n = len(e.coordinates)
        self.elementwise = isinstance(e._mass(e.p, [0.1] * n, STACKED), list)

    def mass_matrix(self, q) -> np.ndarray:
        e = self.e
        if not self.elementwise:
            return np.array([e.mass_matrix(x) for x in q]).reshape(len(q), *[len(e.coordinates)] * 2)
        return _stack(e._mass(e.p, list(q.T), STACKED), len(q))

    def coriolis_forces(self, q, qd) -> np.ndarray:
        """C(q, q') q'."""
        e = self.e
        if not self.elementwise:
            return np.array([e.coriolis_matrix(x, v) @ v for x, v in zip(q, qd)]).reshape(q.shape)
        return (_stack(e._coriolis(e.p, list(q.T), list(qd.T), STACKED), len(q)) @ qd[..., None])[..., 0]

    def gravity(self, q) -> np.ndarray:
        e = self.e
        if not self.elementwise:
            return np.array([e.gravity(x) for x in q]).reshape(q.shape)
        return _stack(STACKED.vector(e._gravity(e.p, list(q.T), STACKED)), len(q))

    def accelerations(self, q, qd, u) -> np.ndarray:
        """q'' = M^-1 (B u - C q' - G) at each state (eq 3.1.21)."""
        rhs = u @ self.e.input_matrix().T - self.coriolis_forces(q, qd) - self.gravity(q)
        return np.linalg.solve(self.mass_matrix(q), rhs[..., None])[..., 0]


def _stack(entries, N: int) -> np.ndarray:
    """A nested list of arrays of N values and constants as one (N, ...) array."""
    if isinstance(entries, list):
        return np.stack([_stack(x, N) for x in entries], axis=1)
    return np.broadcast_to(np.asarray(entries, float), (N,))


def _solve(M, b) -> list:
    """x with M x = b, M a small nested list: Cramer's rule for 1 and 2 coordinates,
    Gaussian elimination with partial pivoting beyond (a zero pivot: ZeroDivisionError)."""
    n = len(b)
    if n == 1:
        return [b[0] / M[0][0]]
    if n == 2:
        (a, c), (d, e) = M
        det = a * e - c * d
        return [(b[0] * e - c * b[1]) / det, (a * b[1] - d * b[0]) / det]
    A = [list(row) + [bi] for row, bi in zip(M, b)]
    for i in range(n):
        k = max(range(i, n), key=lambda r: abs(A[r][i]))
        A[i], A[k] = A[k], A[i]
        for r in range(i + 1, n):
            f = A[r][i] / A[i][i]
            A[r] = [x - f * y for x, y in zip(A[r], A[i])]
    x = [0.0] * n
    for i in reversed(range(n)):
        x[i] = (A[i][n] - sum(A[i][j] * x[j] for j in range(i + 1, n))) / A[i][i]
    return x


@dataclass(frozen=True)
class GrowthFamily:
    """How the other parameters change as the growth parameter P grows.

    ``grow(params, P)`` is the parameter set at P; ``substitution(k, epsilon)``
    writes the dimensionless groups ``k`` (sympy symbols) in terms of
    epsilon ~ 1/P, the symbolic form of the same growth that the derivation
    takes the limit of; ``expected_order`` is the morph's convergence order
    (error ~ P^-p) that the derivation proves and the studies measure;
    ``rules`` and ``held`` state the same growth on the parameters, for the
    automatic morph (``mechanism.limit.Family``: every parameter without a rule
    is held, a held quantity is (unit, definition)).
    """

    name: str
    doc: str
    expected_order: int
    grow: Callable
    substitution: Callable | None = None
    rules: dict = field(default_factory=dict)
    held: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Framing:
    """What a camera keeps in view of a system, in its reference length.

    ``moving``: (kind, name) of the moving parts, kind ``geom`` or ``body``
    (their world positions); ``anchors``: fixed world points kept in view when
    near (the pivot); ``min_half``/``max_half``: the view's least half-height
    and the largest a fixed camera may take, in reference lengths;
    ``anchor_half``: the largest with the anchors in view (beyond it they are
    dropped as far); ``rotary``: the view turns with an arm about the vertical;
    ``front``: geoms drawn nearer the camera than the rest of the plane (the
    swinging link and bob, which would pass behind the cart or the first link);
    ``spatial``: the moving parts swing in two axes, so the view is oblique (from above
    and off the plane's normal) to show both.
    """

    moving: tuple
    anchors: tuple = ()
    min_half: float = 1.5
    max_half: float = 6.0
    anchor_half: float = 20.0
    rotary: bool = False
    front: tuple = ()
    spatial: bool = False


@dataclass(frozen=True)
class BasinSettings:
    """A system's basin defaults (``studies.basin``): its value is the default of every
    system that declares none; a system module declares its own where it measured them.

    ``ranges``: (lo, hi) of the target's position-like dimensionless coordinate and of
    its angle; ``horizon``: the closed loop's duration in t/gamma (None: the system's
    ``closed_loop_horizon``); ``timestep``: the models' timestep [s] (None: the model's
    own); ``decades``: the default growth values are the reference length times
    ``logspace(*decades, 10)``; ``grid``: states per axis."""

    ranges: tuple = ((-5.0, 5.0), (-1.5, 1.5))
    horizon: float | None = None
    timestep: float | None = None
    decades: tuple = (0.5, 2.5)
    grid: int = 30


class System:
    """Base of every system: one subclass per physical system carries all its facts.

    A subclass sets the class attributes below and writes, as static functions
    of (parameters, q, q', backend): ``mass_matrix``, ``coriolis_matrix``,
    ``gravity``, ``input_matrix`` (full form), the same with suffix ``_n``
    (dimensionless form, parameters = the groups of ``groups``) and, if it
    morphs, with suffix ``_m`` (morphed form); ``lagrangian`` (the stated
    kinematics and energies, for the independent derivation) and ``mjcf`` (the
    MuJoCo model). Defining the subclass (with a ``name``) in a module of
    ``morphval.systems`` or in a file given to ``systems.load_file`` is all it
    takes for every command to know it.

    Every fact a command needs of a system is a class attribute declared here with its
    default (as dm_control's ``control.Task`` declares its hooks), so a new system has
    them by definition and no module lists systems: ``default_controller`` and its
    ``closed_loop_state`` and ``closed_loop_horizon``, ``basin`` (``BasinSettings``),
    ``stabilizable`` (an LQR at the upright exists), ``thesis`` (one of the thesis's own,
    which the report and the bench cover), ``rolls`` (the rolling monitors apply).
    """

    name: str = ""
    title: str = ""
    section: str = ""
    Params: type = Params
    coordinates: tuple[str, ...] = ()
    dimensionless_coordinates: tuple[str, ...] = ()
    inputs: tuple[str, ...] = ()
    #: (low, high) of each coordinate and rate for random states
    state_ranges: tuple[tuple[float, float], ...] = ()
    rate_range: float = 3.0
    variants: tuple[str, ...] = ("joint",)
    #: the parameter that is the dimensionless length unit (the target's natural length)
    reference_length: str = ""
    #: the parameter that is the dimensionless mass unit (the thesis's divisor of the rows)
    reference_mass: str = ""
    #: what the camera keeps in view (``output.camera``)
    framing: Framing = Framing(moving=())
    #: morphing: the target System subclass, the growth parameter and its families
    target: type | None = None
    growth_parameter: str | None = None
    families: tuple[GrowthFamily, ...] = ()
    #: per coordinate, +1 or -1: target dimensionless coordinate = sign * original's
    target_signs: tuple[int, ...] = ()
    #: the control law ``controllers.make`` builds by default, the full-form state it
    #: starts from in the benchmarks, and the closed-loop horizon of the growth
    #: studies in dimensionless time (long enough for the law to settle)
    default_controller: str | None = None
    closed_loop_state: tuple[float, ...] = ()
    closed_loop_horizon: float = 60.0
    #: the basins' default box, horizon, timestep, values and grid (``studies.basin``)
    basin: BasinSettings = BasinSettings()
    #: the linearization at the upright is stabilizable, so ``controllers.lqr`` serves
    #: the system (False where the target's is not: the LQR's morph has no target law)
    stabilizable: bool = True
    #: one of the thesis's own systems (chapters 3-6): the report's LQR section and the
    #: bench's start-up cross-check cover these; a system of one's own is not
    thesis: bool = False
    #: a ball rolls on a track: the rolling monitors apply (``sim.monitors``), and the
    #: subclass writes ``ball_centre``, ``contact_normal``, ``on_track``, ``track_geom``
    #: and ``friction``
    rolls: bool = False

    def __init__(self, params: Params | None = None, **values):
        if params is not None and values:
            params = params.replace(**values)
        self.params = params if params is not None else self.Params(**values)

    def __repr__(self):
        return f"{type(self).__name__}({self.params})"

    # ---- equations --------------------------------------------------------
    def equations(self, form: str = "full", *, symbolic: bool = False,
                  family: str | None = None) -> Equations:
        """The equations of motion in ``form`` (see FORMS).

        With ``symbolic=True`` the parameters (or groups) are sympy symbols and
        the backend is sympy; otherwise they are this system's numbers.
        """
        self.check_form(form)
        xp = sympy_backend() if symbolic else NUMPY
        if form == "full":
            p = self.Params.symbols() if symbolic else self.params
        elif symbolic:
            p = self.group_symbols(form)
        elif form == "dimensionless":
            p = self.dimensionless_groups()
        else:
            p = self.morphed_groups(family)
        sfx = _SUFFIX[form]
        return Equations(self.name, form, self.form_coordinates(form), p, xp,
                         getattr(self, "mass_matrix" + sfx),
                         getattr(self, "coriolis_matrix" + sfx),
                         getattr(self, "gravity" + sfx),
                         getattr(self, "input_matrix" + sfx))

    def check_form(self, form: str) -> None:
        if form not in FORMS:
            choice("form", form, FORMS)
        if form == "morphed" and self.target is None:
            raise InputError("form", f"{self.name} does not morph; forms: full, dimensionless")

    def check_variant(self, variant: str) -> None:
        """An InputError unless ``variant`` is one of this system's model variants."""
        choice(f"variant of {self.name}", variant, self.variants)

    def form_coordinates(self, form: str) -> tuple[str, ...]:
        """The coordinates of ``form``: the morphed form's are the target's dimensionless ones."""
        if form == "full":
            return self.coordinates
        if form == "morphed":
            return self.target.dimensionless_coordinates
        return self.dimensionless_coordinates

    def form_inputs(self, form: str) -> tuple[str, ...]:
        return self.inputs if form == "full" else tuple(f"{u}_N" for u in self.inputs)

    def dimensionless_groups(self):
        """The numeric groups k1..k9 (and gamma) of this system's parameters."""
        self.check_dimensionless()
        return types.SimpleNamespace(**self.groups(self.params, NUMPY))

    def group_symbols(self, form: str = "dimensionless"):
        import sympy as sp

        names = self.groups(self.Params.symbols(), sympy_backend()).keys()
        if form == "morphed":
            names = self.morphed_group_names()
        return types.SimpleNamespace(**{k: sp.Symbol(k, real=True) for k in names})

    def check_dimensionless(self) -> None:
        """Raise ParameterError where the dimensionless form does not apply."""

    @staticmethod
    def dimensionless_assumptions(p) -> dict:
        """Parameter symbol -> the value the dimensionless form assumes (default none)."""
        return {}

    def dimensionless_applies(self) -> bool:
        try:
            self.check_dimensionless()
        except ParameterError:
            return False
        return True

    def extra_parameter_sets(self) -> list:
        """Parameter sets the cross-check adds to the random ones (default none)."""
        return []

    # ---- to be provided by subclasses --------------------------------------
    @staticmethod
    def groups(p, xp) -> dict:
        """The dimensionless groups (Tables 3.1, 4.1, 5.1, 6.1) and gamma."""
        raise NotImplementedError

    @staticmethod
    def scaling_terms(p, xp) -> dict:
        """S, q0, s_u and E (see Scaling) as lists, for numbers or symbols."""
        raise NotImplementedError

    @staticmethod
    def lagrangian(p):
        """The stated kinematics and energies as a ``lagrange.Lagrangian`` in the
        sympy parameters ``p``: what the independent derivation starts from."""
        raise NotImplementedError

    def scaling(self) -> Scaling:
        """The numeric map between this system's dimensional and dimensionless states."""
        self.check_dimensionless()
        terms = self.scaling_terms(self.params, NUMPY)
        return Scaling(gamma=float(self.groups(self.params, NUMPY)["gamma"]),
                       **{k: np.array(v, dtype=float) for k, v in terms.items()})

    def morphed_group_names(self) -> tuple[str, ...]:
        raise NotImplementedError

    def morphed_groups(self, family: str | None = None):
        """Numeric groups of the morphed form: the limit for ``family``."""
        raise NotImplementedError

    def growth_substitution(self, family, k, epsilon) -> dict:
        """The groups ``k`` (sympy symbols) in terms of epsilon ~ 1/P under ``family``
        (``GrowthFamily.substitution``)."""
        return self.growth_family(family).substitution(k, epsilon)

    def morphed_values(self, k, family=None) -> dict:
        """Morphed-form group symbol -> what it is in the original's groups ``k`` before
        the limit (default: none differ), e.g. the arms' k1 k9^2 + k8 for the target's k1."""
        return {}

    def target_params(self, family: str | None = None):
        """The target system's parameters in the limit of growth."""
        raise NotImplementedError

    def mjcf(self, variant: str = "joint"):
        """The PyMJCF model of this system (the model contract of the README)."""
        raise NotImplementedError

    # ---- morphing, written once ------------------------------------------
    def growth_family(self, family: str | None = None) -> GrowthFamily:
        """The growth family ``family`` (default: the first)."""
        if not self.families:
            raise InputError("family", f"{self.name} does not morph")
        if family is None:
            return self.families[0]
        for f in self.families:
            if f.name == family:
                return f
        choice(f"family of {self.name}", family, self.family_names())

    @classmethod
    def family_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in cls.families)

    def family(self, family: str | None) -> str:
        """The name of the growth family ``family``, checked (default: the first)."""
        return self.growth_family(family).name

    def grow(self, value: float, family: str | None = None) -> "System":
        """This system with its growth parameter set to ``value`` under ``family``."""
        return type(self)(self.growth_family(family).grow(self.params, value))

    def reference(self) -> float:
        """The reference length [m]: the unit of the dimensionless lengths."""
        return float(getattr(self.params, self.reference_length))

    def target_system(self, family: str | None = None) -> "System":
        """The target at the limit of growth."""
        return self.target(self.target_params(family))

    def behind(self, form: str, family: str | None = None) -> "System":
        """The dimensional system whose model and scaling stand behind ``form``:
        this one for full and dimensionless, the target at the limit for morphed."""
        return self.target_system(family) if form == "morphed" else self

    def to_target(self, q, qd):
        """Dimensionless (q, q') of this system (arrays whose last axis is the
        coordinates) in the target's coordinates: D q with D = diag(target_signs)."""
        return self._signed(q, self.dimensionless_coordinates), \
            self._signed(qd, self.dimensionless_coordinates)

    def from_target(self, q, qd):
        """The target's dimensionless (q, q') in this system's coordinates (D^-1 = D)."""
        coords = self.target.dimensionless_coordinates
        return self._signed(q, coords), self._signed(qd, coords)

    def _signed(self, x, coords):
        x = np.asarray(x, float)
        if x.shape[-1:] != (len(coords),):
            raise InputError("state", f"a state of {self.name} in these coordinates needs "
                             f"{len(coords)} coordinates {coords}, got shape {x.shape}")
        return np.array(self.target_signs, float) * x

    # ---- shared helpers ---------------------------------------------------
    def random_state(self, rng: np.random.Generator):
        """A random (q, q') within ``state_ranges`` and +-``rate_range``."""
        q, qd, _ = self.random_states(rng, 1)
        return q[0], qd[0]

    def random_states(self, rng: np.random.Generator, count: int, inputs: int = 0):
        """``count`` random (q, q', u) as (count, n), (count, n) and (count, ``inputs``)
        arrays, q in ``state_ranges``, q' in +-``rate_range`` and u in [-1, 1]: the very
        numbers ``rng.uniform`` would draw state by state, q, then q', then u
        (``Generator.uniform`` is lo + (hi - lo) U of the same stream)."""
        lo, hi = np.array(self.state_ranges, float).T
        rate = np.full(len(lo), float(self.rate_range))
        lo = np.concatenate([lo, -rate, -np.ones(inputs)])
        hi = np.concatenate([hi, rate, np.ones(inputs)])
        x = lo + (hi - lo) * rng.random((count, len(lo)))
        n = len(rate)
        return x[:, :n], x[:, n:2 * n], x[:, 2 * n:]
