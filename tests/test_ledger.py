"""The equation ledger (tests/ledger/): every numbered motion equation of
chapters 3-6 as printed, against a second, independent derivation.

Every script must exit 0 having reported exactly the relations it transcribes
(a script that crashes midway leaves the rest of its equations unchecked), every
printed relation must hold except those that inherit an erratum of
``morphval.errata``, and the errata the ledger finds must be exactly the
package's list of motion-equation errata (the ledger does not cover the
control laws or the nomenclature).
"""
import importlib.util
import pathlib
import re
import shutil
import subprocess
import sys

import pytest

from morphval.checks.errata import ERRATA

LEDGER = pathlib.Path(__file__).resolve().parent / "ledger"

#: The relations each script reports: one per ``chk(...)`` call. Every script is
#: straight-line code (no loop or branch around a ``chk``), so the number of calls
#: in its source is the number of PASS/FAIL/ERRATUM lines it must print; counted
#: from the scripts and matching their printed output and summary lines. Adding or
#: removing a relation means updating its count here.
RELATIONS = {
    "ch3_1_ball_beam.py": 47,   # 3.1.1-3.1.52
    "ch3_2_ball_arc.py": 67,    # 3.2.1-3.2.49, 3.3.1-3.3.9
    "ch4_cart_rotary.py": 27,   # 4.1.1-4.1.13, 4.2.1-4.2.12, 4.3.1-4.3.4
    "ch5_pendubot.py": 36,      # 5.1.1-5.1.40
    "ch6_two_link.py": 34,      # 6.1.1-6.1.20, 6.3.1-6.3.16, 6.4.1-6.4.6
}
VERDICT = re.compile(r"^(PASS|FAIL|ERRATUM-HOLDS|ERRATUM)\s+(\S+)", re.MULTILINE)
SUMMARY = re.compile(r"^==== .*: (\d+) checks, \d+ FAIL ====$", re.MULTILINE)


def start(script):
    return subprocess.Popen([sys.executable, script.name], cwd=script.parent, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)


#: the sections whose equations each script transcribes (an erratum's equation starts with one)
SECTIONS = {
    "ch3_1_ball_beam.py": ("3.1.",),
    "ch3_2_ball_arc.py": ("3.2.", "3.3."),
    "ch4_cart_rotary.py": ("4.",),
    "ch5_pendubot.py": ("5.",),
    "ch6_two_link.py": ("6.",),
}
#: one test group per script: ``--dist loadgroup`` sends the tests reading a script's output
#: to one xdist worker, so each script runs once in a session, and the five spread over the
#: workers like any other tests
SCRIPTS = [pytest.param(name, marks=pytest.mark.xdist_group(f"ledger-{name}"), id=name[:-3])
           for name in RELATIONS]


@pytest.fixture(scope="module", params=SCRIPTS)
def run(request):
    """One script run: (name, output, exit status). Up to a minute of CPU each; 1800 s bounds
    a hung script generously (two cores shared by busy jobs took 10 to 18 min over the five)."""
    proc = start(LEDGER / request.param)
    return request.param, proc.communicate(timeout=1800)[0], proc.returncode


def verdicts(text):
    return VERDICT.findall(text)


def incomplete(text, status, relations):
    """Why a script's run does not count as a full ledger run (an empty list if it does)."""
    found = len(verdicts(text))
    summary = SUMMARY.findall(text)
    why = []
    if status != 0:
        why.append(f"exit status {status}")
    if found != relations:
        why.append(f"{found} relations reported, {relations} expected")
    if summary != [str(relations)]:
        why.append(f"summary line {summary}, expected [{relations!r}]")
    return why


def motion_errata():
    return {e.equation for e in ERRATA if e.topic == "motion"}


def test_the_declared_counts_are_the_scripts_checks():
    on_disk = sorted(p.name for p in LEDGER.glob("ch*.py"))
    assert on_disk == sorted(RELATIONS) == sorted(SECTIONS)
    for name, relations in RELATIONS.items():
        assert len(re.findall(r"\bchk\(", (LEDGER / name).read_text())) == relations, name


def test_every_motion_erratum_is_in_one_scripts_sections():
    """So that the errata each script finds in its own sections are, together, the list."""
    for equation in motion_errata():
        assert len([n for n, s in SECTIONS.items() if equation.startswith(s)]) == 1, equation


def test_the_script_runs_to_the_end(run):
    name, text, status = run
    why = incomplete(text, status, RELATIONS[name])
    assert not why, f"{name}: {why}\n{text[-2000:]}"


def test_every_printed_equation_holds_or_is_an_erratum(run):
    name, text, _ = run
    bad = [" ".join(v) for v in verdicts(text) if v[0] in ("FAIL", "ERRATUM-HOLDS")]
    assert not bad, f"{name}: {bad}"


def test_the_scripts_errata_are_the_package_errata_of_its_sections(run):
    name, text, _ = run
    found = {eq for tag, eq in verdicts(text) if tag == "ERRATUM"}
    assert found == {eq for eq in motion_errata() if eq.startswith(SECTIONS[name])}


def test_a_script_that_crashes_midway_fails(tmp_path):
    """The old test's blind spot: a crash after 20 checks (its only count bar)."""
    source = (LEDGER / "ch4_cart_rotary.py").read_text().splitlines(keepends=True)
    calls = [i for i, line in enumerate(source) if line.startswith("chk(")]
    source.insert(calls[20] + 1, "raise RuntimeError('injected')\n")
    shutil.copy(LEDGER / "common.py", tmp_path)
    crashed = tmp_path / "ch4_cart_rotary.py"
    crashed.write_text("".join(source))
    proc = start(crashed)
    text = proc.communicate(timeout=300)[0]
    assert "RuntimeError: injected" in text
    assert len(verdicts(text)) == 21 and not [v for v in verdicts(text) if v[0] != "PASS"]
    why = incomplete(text, proc.returncode, RELATIONS["ch4_cart_rotary.py"])
    assert why == ["exit status 1", "21 relations reported, 27 expected",
                   "summary line [], expected [27]"]


def ledger_module(name):
    """tests/ledger/<name>.py imported under a name of its own (it seeds nothing)."""
    spec = importlib.util.spec_from_file_location(f"ledger_{name}", LEDGER / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_fast_zero_proofs_prove_identities_and_never_a_nonzero():
    """The two exact zero proofs, written apart (the package's ``trig_polynomial_zero``:
    the angles' integer lattice and division by a Groebner basis; the ledger's
    ``circle_zero``: pairwise sums and multiples and the circle's normal form), prove trig
    identities of sums, rational and related angles included, and never call a nonzero
    expression zero (there they may only decline, and each ``is_zero`` falls back to
    simplify)."""
    import sympy as sp

    from morphval.checks.derivation import is_zero, trig_polynomial_zero

    common = ledger_module("common")
    a, b, m, R = sp.symbols("a b m R", positive=True)
    c = R * a / (R + m)  # with m a / (R + m), a sum a
    identities = [sp.sin(a) ** 2 + sp.cos(a) ** 2 - 1,
                  sp.cos(a + b) - sp.cos(a) * sp.cos(b) + sp.sin(a) * sp.sin(b),
                  m * R * sp.sin(2 * a) / (R + m) - 2 * m * R * sp.sin(a) * sp.cos(a) / (m + R),
                  (sp.cos(a - b) ** 2 - 1) / m + sp.sin(a - b) ** 2 / m,
                  sp.sin(a) - sp.sin(c) * sp.cos(a - c) - sp.cos(c) * sp.sin(a - c),
                  sp.cos(3 * c) - 4 * sp.cos(c) ** 3 + 3 * sp.cos(c)]
    nonzero = [sp.sin(a) ** 2 - sp.cos(a) ** 2, sp.cos(a + b) - sp.cos(a) * sp.cos(b),
               sp.sin(a) - a, sp.sqrt(1 - sp.sin(a) ** 2) + sp.cos(a), m / R - 1,
               sp.sin(a) - sp.sin(c) * sp.cos(a - c), sp.cos(3 * c) - sp.cos(c) ** 3]
    for prove, zero in ((trig_polynomial_zero, is_zero), (common.circle_zero, common.is_zero)):
        assert all(prove(e) for e in identities), prove
        assert not any(prove(e) for e in nonzero), prove
        assert all(zero(e) for e in identities), zero
        assert not any(zero(e) for e in nonzero), zero
