"""The equation ledger (tests/ledger/): every numbered motion equation of
chapters 3-6 as printed, against a second, independent derivation.

Every printed relation must hold except those that inherit an erratum of
``morphval.errata``, and the errata the ledger finds must be exactly the
package's list of motion-equation errata (the ledger does not cover the
control laws or the nomenclature).
"""
import pathlib
import subprocess
import sys

import pytest

from morphval.checks.errata import ERRATA

LEDGER = pathlib.Path(__file__).resolve().parent / "ledger"
SCRIPTS = sorted(p.name for p in LEDGER.glob("ch*.py"))


@pytest.fixture(scope="module")
def outputs():
    """Run the five scripts concurrently (about 80 s of CPU in all)."""
    procs = {name: subprocess.Popen([sys.executable, name], cwd=LEDGER, text=True,
                                    stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
             for name in SCRIPTS}
    return {name: p.communicate(timeout=600)[0] for name, p in procs.items()}


def verdicts(text):
    return [line.split(None, 2) for line in text.splitlines()
            if line.startswith(("PASS", "FAIL", "ERRATUM"))]


def test_every_printed_equation_holds_or_is_an_erratum(outputs):
    for name, text in outputs.items():
        lines = verdicts(text)
        assert len(lines) >= 20, f"{name} ran too few checks:\n{text[-2000:]}"
        bad = [" ".join(v) for v in lines if v[0] in ("FAIL", "ERRATUM-HOLDS")]
        assert not bad, f"{name}: {bad}"


def test_ledger_errata_are_the_package_errata(outputs):
    found = {v[1] for text in outputs.values() for v in verdicts(text) if v[0] == "ERRATUM"}
    listed = {e.equation for e in ERRATA if e.topic == "motion"}
    assert found == listed
    passed = sum(v[0] == "PASS" for text in outputs.values() for v in verdicts(text))
    assert passed >= 150
