"""``morphval synthesize``: the inverse morph (``mechanism.synthesize``).

The default run derives a restricted enumeration (two descriptions, each with its first
link growing: the rotary pendulum and the pendubot, each at every equilibrium and with
every set of driven joints) and checks one candidate in MuJoCo; the whole enumerations of
the targets, every candidate checked, are marked slow (2 to 3 minutes each).
"""
import json

import pytest

from morphval.cli import main
from morphval.mechanism import synthesize as S
from morphval.systems import SYSTEMS

P = S.Part
#: the thesis's rotary pendulum (section 4.2): a rod on a turntable, a rod hinged in the
#: plane at its tip, its coordinate zero upright
ROTARY = (P("rod", "turntable", 0, ""), P("rod", "hinge", 1, "up"))
#: the pendubot (section 5.1): q1 from down, q2 relative, the shoulder driven
PENDUBOT = (P("rod", "hinge", 0, "down"), P("rod", "hinge", 1, "along"))
#: the rotary pendulum with its pole's coordinate zero hanging: its limit is a cart with
#: a hanging pendulum (a gantry crane), not the cart-pole
HANGING = (P("rod", "turntable", 0, ""), P("rod", "hinge", 1, "down"))


def _run(argv, capsys):
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.mark.parametrize("argv", [["synthesize", "pendulum"],
                                  ["synthesize", "cart_pole", "--bodies", "0"],
                                  ["synthesize", "cart_pole", "--bodies", "4"],
                                  ["synthesize", "cart_pole", "--workers", "0"],
                                  ["synthesize", "cart_pole", "--bodies", "two"],
                                  ["synthesize", "two_link"]])
def test_bad_input_exits_2_with_one_line(argv, capsys):
    code, out, err = _run(argv, capsys)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "error" in err


def _mirror(parts):
    return tuple(P(p.kind, p.joint, p.parent, p.option, -1) for p in parts)


def test_mirror_images_and_renamings_are_one_mechanism():
    assert S.canonical(_mirror(ROTARY)) == S.canonical(ROTARY)
    assert S.canonical(HANGING) != S.canonical(ROTARY)  # another coordinate: not merged
    # a branch: the two children of body 1 listed in either order are one tree
    arm, rod, mass = (P("rod", "hinge", 0, "down"), P("rod", "hinge", 1, "along"),
                      P("mass", "slide", 1, "along"))
    a, b = (arm, rod, mass), (arm, mass, rod)
    assert S.canonical(a) == S.canonical(b)
    count, kept = S.distinct(2)
    keys = [S.canonical(parts) for parts in kept]
    assert len(set(keys)) == len(keys) < count
    # every variant is the mirror image (or a sign) of exactly one kept description
    assert {S.canonical(parts) for parts in S.variants(2)} == set(keys)


def test_one_configuration_in_two_coordinates_is_one_candidate():
    """The pendubot with link 1 up (q1* = pi from down) is the same configuration as the
    description whose q1 is zero upright at q1* = 0; with link 1 hanging it is not."""
    up_zero = (P("rod", "hinge", 0, "up"), P("rod", "hinge", 1, "along"))
    assert S.configuration(PENDUBOT, {"q1": "pi"}) == S.configuration(up_zero, {"q1": "0"})
    assert S.configuration(PENDUBOT, {"q1": "pi"}) != S.configuration(PENDUBOT, {"q1": "0"})
    mirrored = S.configuration(_mirror(PENDUBOT), {"q1": "pi"})
    assert mirrored == S.configuration(PENDUBOT, {"q1": "pi"})


@pytest.fixture(scope="module")
def restricted():
    """The restricted enumeration for the cart-pole, derived (its MuJoCo checks apart), in
    this process (``workers=1``: two worker processes would each load the package for
    three derivations; the enumeration on workers is the slow whole runs' below)."""
    keep = {S.canonical(p) for p in (ROTARY, PENDUBOT)}
    return S.synthesize("cart_pole", mujoco=False, workers=1,
                        restrict=lambda parts, grows: S.canonical(parts) in keep and grows == "L1")


def _found(doc, parts):
    """The candidates of ``doc`` whose description is ``parts`` up to mirror images."""
    key = S.canonical(parts)
    return [c for c in doc["candidates"] if S.canonical(tuple(P(**p) for p in c["parts"])) == key]


def test_rotary_pendulum_and_pendubot_are_found(restricted):
    """Their limits verified against the cart-pole's description (``verify``), with the
    thesis's orders (sections 4.3, 5.1.4) and carts (the arm's and link 1's tip masses)."""
    assert restricted["enumerated"] == 2 * 3  # two descriptions, three actuator subsets each
    rotary, pendubot = _found(restricted, ROTARY), _found(restricted, PENDUBOT)
    assert len(rotary) == 1 and len(pendubot) == 1, [c["words"] for c in restricted["candidates"]]
    assert (rotary[0]["order"], pendubot[0]["order"]) == (2, 1)
    assert rotary[0]["cart_mass_ratio"] == pendubot[0]["cart_mass_ratio"] == "m1/m2"
    assert pendubot[0]["star"] == {"q1": "pi"}  # the lever against gravity
    for c in rotary + pendubot:
        assert [(a["joint"], a["gear"]) for a in c["description"]["actuators"]] == [("q1", 1.0)]
        assert c["renaming"] == {"m_p": "m2", "l": "L2"}


def test_a_limit_that_differs_is_not_listed(restricted):
    """The pendubot's limit at its hanging lever (q1* = 0, link 2 along link 1, so hanging
    too) is a gantry crane (G[theta] of the other sign): derived, and not listed; nor are
    the limits with another set of driven joints (the acrobot's: B differs)."""
    assert all(c["star"] != {"q1": "0"} for c in _found(restricted, PENDUBOT))
    assert len(restricted["candidates"]) == 2
    assert all(c["actuated"] == [1] for c in restricted["candidates"])


def test_a_candidate_is_verified_in_mujoco(restricted):
    """The pendubot's candidate: MuJoCo's M, bias and B agree, and its open-loop study's
    fitted order is the derived one within the studies' 0.15."""
    (c,) = _found(restricted, PENDUBOT)
    match = {k: c[k] for k in ("actuated", "gears", "star", "order")}
    match.update(signs=c["target_signs"], renaming=c["renaming"])
    checked = S._verify(("cart_pole", "synth_test_pendubot", PENDUBOT, c["grows"], match))
    assert checked["verified"] and checked["crosscheck"]["passed"]
    # the candidate joined the registry for its checks only
    assert "synth_test_pendubot_target" not in S.targets()
    assert not {"synth_test_pendubot", "synth_test_pendubot_target"} & set(dict.keys(SYSTEMS))
    assert isinstance(checked["study_order"], float)
    assert abs(checked["study_order"] - c["order"]) <= 0.15


def test_candidates_are_typed_as_the_contract_says(restricted):
    doc = json.loads(json.dumps(restricted))
    assert {"target", "bodies", "enumerated", "candidates"} <= set(doc)
    assert doc["target"] == "cart_pole" and doc["bodies"] == 2
    for c in doc["candidates"]:
        assert isinstance(c["description"], dict) and c["description"]["joints"]
        assert isinstance(c["grows"], str) and isinstance(c["order"], int)
        assert isinstance(c["cart_mass_ratio"], str)
        assert {"verified", "crosscheck", "study_order"} <= set(c)  # null: not checked here
    assert all(c["name"] in S.text(restricted) for c in doc["candidates"])


def test_no_candidate_is_exit_1_with_a_reason(capsys, monkeypatch):
    monkeypatch.setattr(S, "jobs", lambda target, bodies: (0, []))
    code, out, err = _run(["synthesize", "cart_pole"], capsys)
    assert code == 1 and "no candidate" in out and "no candidate" in err


# ---- the whole enumerations (minutes each) ------------------------------------------------
@pytest.mark.slow
def test_cart_pole_whole_enumeration(tmp_path):
    doc = S.synthesize("cart_pole", out=str(tmp_path))
    assert json.loads((tmp_path / "synthesize_cart_pole.json").read_text())["candidates"]
    # the rotary pendulum's pole from down: a crane, not listed
    assert _found(doc, ROTARY) and _found(doc, PENDUBOT) and not _found(doc, HANGING)
    assert S.passed(doc)
    for c in doc["candidates"]:  # the contract's types, on checked candidates
        assert isinstance(c["verified"], bool) and isinstance(c["crosscheck"]["passed"], bool)
        assert isinstance(c["study_order"], float)


@pytest.mark.slow
def test_ball_beam_finds_the_ball_on_an_arc():
    doc = S.synthesize("ball_beam")
    arcs = [c for c in doc["candidates"] if "roll" in c["words"] and "arc_top" in c["words"]]
    assert arcs and all(c["verified"] for c in arcs)


@pytest.mark.slow
def test_cart_pole_fa_finds_the_two_link_arm():
    doc = S.synthesize("cart_pole_fa")
    arms = [c for c in doc["candidates"] if c["words"].startswith("1: rod on hinge")
            and "2: rod on hinge of 1" in c["words"]]
    assert arms and all(c["verified"] for c in arms)


def test_an_interrupted_run_leaves_no_output(tmp_path, capsys, monkeypatch):
    """A Ctrl-C before the end (here: as the candidates are gathered) is exit 130 and
    writes nothing: the document is written whole at the end, atomically."""
    def interrupted(target, results):
        raise KeyboardInterrupt
    monkeypatch.setattr(S, "jobs", lambda target, bodies: (0, []))
    monkeypatch.setattr(S, "_candidates", interrupted)
    code, out, err = _run(["synthesize", "cart_pole", "--out", str(tmp_path / "o")], capsys)
    assert code == 130 and "interrupted" in err
    assert not (tmp_path / "o").exists() or not list((tmp_path / "o").iterdir())
