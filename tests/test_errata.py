"""Each erratum: the printed form provably fails and the corrected form holds."""
import pytest

from morphval.checks.errata import ERRATA

KINDS = {"typo", "sign", "error", "truncation"}


@pytest.mark.parametrize("erratum", ERRATA, ids=[f"{e.equation}-{i}" for i, e in enumerate(ERRATA)])
def test_printed_fails_and_correction_holds(erratum):
    assert erratum.kind in KINDS
    printed_holds, correct_holds = erratum.check()
    assert not printed_holds, f"({erratum.equation}) as printed holds: not an erratum"
    assert correct_holds, f"({erratum.equation}) correction does not hold"

