"""Shared fixtures: every check is parametrized over systems (dm_control's suite_test habit)."""
import numpy as np
import pytest

from morphval import mechanism  # noqa: F401 - provides the described systems to systems.SYSTEMS
from morphval import systems as S

SYSTEM_NAMES = list(S.SYSTEMS)
MORPH_CASES = [(name, family) for name in S.morphing() for family in S.SYSTEMS[name].family_names()]


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
