"""Every equilibrium of the grown lever, and the stated target verified against them
(``limit.limits``, ``verify``, ``derive``'s ``equilibria`` and ``target``).

(a) The equilibria are where V's most divergent part is stationary: at each one the
limit is at rest at its origin (G = 0 there), at a point between them a constant force
pushes the cart along rho. (b) Each thesis morph's stated target is verified at the
thesis's q* (section 5.1.4: q1* = pi for the pendubot; 6.4: q1* = pi/2 for the
two-link arm; 3.3: phi* = 0 on the arc; 4.3: the rotary arm, any phi*, 0) and is not
the limit at the other equilibrium, where the pendulum hangs: gravity's row changes
sign. (c) The hanging crane of ``examples/boom_crane.py``, a mechanism whose operating
point hangs, is morphed about the hanging boom without being told (``derive`` verifies
its gantry target there; ``crosscheck`` measures order 1, not ~0 as about the inverted
boom); stated with a target that is the limit nowhere it is a failed morph, exit 1,
naming the first differing term.
"""
import functools
import json
import pathlib
import types

import pytest
import sympy as sp

from morphval import envs, systems as S
from morphval.cli import main
from morphval.errors import InputError
from morphval.mechanism import limit, summary
from morphval.mechanism.examples import PENDUBOT, ROTARY_PENDULUM, TWO_LINK
from morphval.systems.base import sympy_backend

from conftest import MORPH_CASES

ROOT = pathlib.Path(__file__).parents[1]
EXAMPLE = str(ROOT / "examples" / "boom_crane.py")

#: the thesis's q* of each morphing system's grown coordinate, as the text states it
THESIS_STAR = {"pendubot": {"q1": sp.pi}, "two_link": {"q1": sp.pi / 2},
               "ball_arc": {"phi": sp.Integer(0)}, "rotary_pendulum": {"phi": sp.Integer(0)}}
THESIS_CASES = [(n, f) for n, f in MORPH_CASES if n in THESIS_STAR]


@pytest.fixture
def morphval(capsys, loaded_files):
    """``morphval ARGS --system-file FILE...`` run by ``cli.main`` in this process (its exit
    status, stdout and stderr), the registry restored to the package's own afterwards
    (``loaded_files``; a fresh process for each cost ~1.5 s of start-up, and what a
    process adds, exit codes seen by a shell, pipes, signals, is tests/test_cli_process.py's)."""
    def run(*args, files=(EXAMPLE,)):
        extra = [a for f in files for a in ("--system-file", f)]
        code = main([*args, *extra])
        out = capsys.readouterr()
        return types.SimpleNamespace(returncode=code, stdout=out.out, stderr=out.err)
    return run


def _family(name, family=None):
    return limit.family_of(S.get(name), family)


# ---- (a) the equilibria ------------------------------------------------------------
@pytest.mark.parametrize("mech,thesis,repeating,stars", [
    (PENDUBOT, "pendubot", ("L2", "m2", "g"), [sp.pi, 0]),  # q1 from down: upright, hanging
    (TWO_LINK, "two_link", ("L2", "m2", "g"), [sp.pi / 2, -sp.pi / 2]),  # q1 from the right
    (ROTARY_PENDULUM, "rotary_pendulum", ("l", "m_p", "g"), [0])])  # V free of phi: one, 0
def test_every_equilibrium_is_found_upright_first(mech, thesis, repeating, stars):
    limits = list(limit.mechanism_limits(mech, _family(thesis), repeating))
    grown = next(c.original for c in limits[0].coordinates if c.morphed)
    assert [L.star[grown] for L in limits] == stars
    assert all(L.morphs and _gravity_at_rest(L).is_zero_matrix for L in limits)


def _gravity_at_rest(L):
    """The limit's G at its coordinates' origin (every coordinate 0: q = q*)."""
    return sp.simplify(L.gravity.xreplace(dict.fromkeys(L.q, 0)))


def test_between_the_equilibria_the_lever_is_pushed():
    """q1* = pi/2 on the pendubot is no equilibrium: V's divergent part has a slope there,
    and the limit a constant force along rho (a tilted rail): at rho = 0 it is not at rest."""
    L = limit.morph_mechanism(PENDUBOT, _family("pendubot", "tip"), ("L2", "m2", "g"),
                              star={"q1": sp.pi / 2})
    G = _gravity_at_rest(L)
    assert G[0] != 0 and not G[0].free_symbols & set(L.q)


# ---- (b) the thesis's targets --------------------------------------------------------
@functools.lru_cache(maxsize=None)
def thesis_document(name, family):
    return summary.document(S.lookup(name), family=family)


@pytest.mark.parametrize("name,family", THESIS_CASES)
def test_thesis_target_is_verified_at_the_thesis_star(name, family):
    doc = thesis_document(name, family)
    cls = S.lookup(name)
    q0 = cls.scaling_terms(cls.Params.symbols(), sympy_backend())["q0"]
    thesis = {q: sp.sstr(s) for q, s in THESIS_STAR[name].items()}
    assert {q: sp.sstr(q0[cls.coordinates.index(q)]) for q in thesis} == thesis  # Tables 3.1-6.1
    t = doc["target"]
    assert (t["name"], t["stated"], t["verified"], t["star"], t["difference"]) == \
        (cls.target.name, True, True, thesis, None)
    verified = [e for e in doc["equilibria"] if e["target"]["verified"]]
    assert [e["star"] for e in verified] == [thesis] and summary.passed(doc)
    assert doc["coordinates"][[c["original"] for c in doc["coordinates"]].index(
        next(iter(thesis)))]["star"] == thesis[next(iter(thesis))]


@pytest.mark.parametrize("name,family", [c for c in THESIS_CASES if c[0] in ("pendubot", "two_link")])
def test_the_hanging_arm_is_not_the_cart_pole(name, family):
    """At the arm's other equilibrium link 1 hangs and link 2 with it: a pendulum hanging
    from the cart, whose gravity row is the cart-pole's with the opposite sign."""
    (hanging,) = [e for e in thesis_document(name, family)["equilibria"] if not e["target"]["verified"]]
    d = hanging["target"]["difference"]
    assert d["term"] == "G" and d["entry"] == "G[theta]"
    assert sp.simplify(sp.sympify(d["limit"]) + sp.sympify(d["target"])) == 0


def test_derive_json_has_the_contract_shape():
    doc = thesis_document("pendubot", "tip")
    assert set(doc["target"]) == {"name", "stated", "verified", "star", "difference"}
    assert all(set(e) == {"star", "morphs", "order", "target", "limit"} for e in doc["equilibria"])
    assert [e["order"] for e in doc["equilibria"]] == [1, 1]
    json.dumps(doc, allow_nan=False)


# ---- (c) the hanging crane -----------------------------------------------------------
def test_derive_verifies_the_hanging_crane_at_the_hanging_boom(morphval):
    r = morphval("derive", "hanging_crane", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["target"] == {"name": "gantry_crane", "stated": True, "verified": True,
                             "star": {"q1": "0"}, "difference": None}
    assert [(e["star"], e["target"]["verified"]) for e in doc["equilibria"]] == \
        [({"q1": "pi"}, False), ({"q1": "0"}, True)]
    assert doc["coordinates"][0]["star"] == "0" and doc["order"] == 1
    upright = doc["equilibria"][0]["target"]["difference"]
    assert upright["star"] == {"q1": "pi"} and upright["term"] == "M"  # the load above the trolley


def test_crosscheck_morphs_the_hanging_crane_with_order_one(morphval):
    """About the inverted boom (today's q*) the fitted order was 0.006; about the hanging
    one it is the derived 1 (measured 1.010, within ORDER_TOLERANCE)."""
    r = morphval("crosscheck", "hanging_crane", "--states", "10", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["passed"] and len(doc["morphs"]) == 2
    assert all(m["target"] == "gantry_crane" and m["passed"] for m in doc["morphs"])


WRONG = '''
import importlib.util
spec = importlib.util.spec_from_file_location("cranes", {example!r})
cranes = importlib.util.module_from_spec(spec)
spec.loader.exec_module(cranes)
from morphval.mechanism import Actuator, Mechanism, described

#: the gantry crane driven at the cable's hinge instead of the trolley: the limit nowhere
GANTRY_AT_THE_HINGE = Mechanism(
    "gantry_at_the_hinge", parameters=cranes.GANTRY_CRANE.parameters,
    bodies=cranes.GANTRY_CRANE.bodies, joints=cranes.GANTRY_CRANE.joints,
    actuators=(Actuator("u", joint="q2"),))
Wrong = described(GANTRY_AT_THE_HINGE, reference_length="l", reference_mass="m_l")
WronglyTargeted = described(cranes.HANGING_CRANE, name="wrongly_targeted", reference_length="l",
                            reference_mass="m_l", grow="L", target=Wrong,
                            families=(cranes.HELD_MASS,))
'''


@pytest.fixture
def wrong_file(tmp_path):
    path = tmp_path / "wrong.py"
    path.write_text(WRONG.format(example=EXAMPLE))
    return str(path)


def test_a_target_that_is_the_limit_nowhere_fails_naming_the_term(morphval, wrong_file):
    """Matched up to B at the hanging boom (the nearest miss), differing in M at the upright:
    the verdict names B[rho, u], the trolley's force the limit has and the target lacks."""
    r = morphval("derive", "wrongly_targeted", "--json", files=(wrong_file,))
    assert r.returncode == 1, r.stderr
    t = json.loads(r.stdout)["target"]
    assert (t["name"], t["verified"], t["star"]) == ("gantry_at_the_hinge", False, None)
    assert (t["difference"]["star"], t["difference"]["entry"]) == ({"q1": "0"}, "B[rho, u]")
    assert (t["difference"]["limit"], t["difference"]["target"]) == ("1", "0")
    text = morphval("derive", "wrongly_targeted", files=(wrong_file,))
    assert text.returncode == 1
    assert "target: gantry_at_the_hinge NOT VERIFIED" in text.stdout and "B[rho, u]" in text.stdout


def test_a_command_that_needs_the_morph_refuses_a_wrong_target(morphval, wrong_file):
    r = morphval("crosscheck", "wrongly_targeted", "--states", "2", files=(wrong_file,))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "is not the limit at any equilibrium" in r.stderr and "B[rho, u]" in r.stderr


def test_with_no_stated_target_derive_lists_the_limit_at_every_equilibrium():
    """A bare description: each equilibrium with its own limit and proposed target; the
    upright and the hanging pendubot differ in the sign of the pole's gravity."""
    doc = summary.document(PENDUBOT, grow="L1", repeating=("L2", "m2", "g"))
    assert [e["star"] for e in doc["equilibria"]] == [{"q1": "pi"}, {"q1": "0"}]
    assert all(e["target"]["stated"] is False and e["target"]["name"] == "pendubot_described_target"
               for e in doc["equilibria"])
    up, down = (sp.Matrix(sp.sympify(e["limit"]["gravity"])) for e in doc["equilibria"])
    assert (up + down).is_zero_matrix and not up.is_zero_matrix
    text = summary.text(doc)
    assert "q1* = 0: morphs, order 1; proposed target" in text
    assert text.count("lim gravity") == 2 and summary.passed(doc)  # above, and the hanging one's


def test_every_form_of_the_hanging_crane_is_about_the_hanging_boom(loaded_files):
    """The scaling every command maps states with (``crosscheck``, ``study``, ``lqr``,
    ``basin``, ``render``, ``envs.load``) has q1* = 0, and balance starts the environment's
    boom hanging (|q1| O(0.01) rad, not near pi, the inverted boom)."""
    S.load_file(EXAMPLE)
    assert list(S.get("hanging_crane").scaling().q0) == [0.0, 0.0]
    env = envs.load("hanging_crane", "balance", random=0)
    env.reset()
    assert abs(env.physics.data.qpos[0]) < 0.1, env.physics.data.qpos


def _bent_crane():
    """The hanging crane with its boom's mass centre off its axis (a quarter of L across):
    its equilibria are neither up nor down, and depend on the masses."""
    import dataclasses
    import importlib.util

    spec = importlib.util.spec_from_file_location("cranes_bent", EXAMPLE)
    cranes = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cranes)
    hanging = cranes.HANGING_CRANE
    boom = dataclasses.replace(hanging.bodies[0], com=("L/2", "L/4"))
    return dataclasses.replace(hanging, name="bent_crane", bodies=(boom, hanging.bodies[1]))


@pytest.mark.slow  # ~40 s alone: two limits at a q* in square roots of the masses
def test_an_equilibrium_off_the_vertical_is_found():
    """Two q* (tan of them set by the masses), pi apart, at each of which the grown lever's
    row of the limit is at rest; the sense of rho there is not a number, so it is asked for
    (one line) unless given."""
    mech = _bent_crane()
    family = limit.Family.hold("L")
    with pytest.raises(InputError, match=r"star: q1\* = .* depends on the parameters"):
        limit.morph_mechanism(mech, family, ("l", "m_l", "g"))
    limits = list(limit.mechanism_limits(mech, family, ("l", "m_l", "g"), sign={"q1": 1}))
    stars = [L.star["q1"] for L in limits]
    assert len(stars) == 2 and all(s.free_symbols for s in stars)
    at = {s: 2.5 for s in stars[0].free_symbols}  # pi_m_b = m_b/m_l = 2.5 at the defaults
    gap = float((stars[0] - stars[1]).xreplace(at)) % (2 * float(sp.pi))
    assert gap == pytest.approx(float(sp.pi), abs=1e-12)
    assert all(sp.simplify(_gravity_at_rest(L)[0]) == 0 and L.morphs for L in limits)


def test_the_verified_limit_is_derived_once_for_the_limit_and_the_equilibria(tmp_path, monkeypatch):
    """``_limit`` (every command's limit) and ``equilibria`` (``derive``'s) store each limit
    on its own: the described acrobot's verified limit, at the upright arm, is read back by
    ``equilibria``, which derives only the hanging one (it derived both)."""
    from morphval import cache
    from morphval.mechanism import system

    monkeypatch.setenv(cache.ENVIRONMENT, str(tmp_path))  # nothing stored yet
    fresh = type("Acrobot", (S.lookup("acrobot"),), {})  # nothing derived in this process
    derived = []
    at = limit._limit_at
    monkeypatch.setattr(limit, "_limit_at", lambda *a: derived.append(a[5]) or at(*a))
    family = fresh.families[0].name
    star = system._limit(fresh, family).star
    assert len(derived) == 1
    verdict = system.equilibria(fresh, family)
    assert verdict.star == star and len(verdict.limits) == 2 and len(derived) == 2
    assert derived[0] != derived[1]
