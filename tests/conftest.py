"""Shared fixtures: every check is parametrized over systems (dm_control's suite_test habit).

The session points every process it starts (its xdist workers and the commands and
scripts the tests run) at one fresh cache directory (``morphval.cache``), so that a
symbolic result derived by one of them is read by the others, and no result of an
earlier run (or of the user's own cache) is read; ``MORPHVAL_CACHE=off`` runs the suite
without a cache. The directory is removed when the session ends.
"""
import os
import shutil
import tempfile

import numpy as np
import pytest

from morphval import cache
from morphval import mechanism  # noqa: F401 - provides the described systems to systems.SYSTEMS
from morphval import systems as S

SYSTEM_NAMES = list(S.SYSTEMS)
MORPH_CASES = [(name, family) for name in S.morphing() for family in S.SYSTEMS[name].family_names()]
#: the session's cache directory, and the environment's value it replaced
_FRESH, _OUTER = pytest.StashKey[str](), pytest.StashKey[str]()


def pytest_configure(config):
    """In the controlling process (a worker inherits its environment): a fresh cache."""
    if os.environ.get("PYTEST_XDIST_WORKER") or \
            os.environ.get(cache.ENVIRONMENT, "").lower() == "off":
        return
    config.stash[_OUTER] = os.environ.get(cache.ENVIRONMENT)
    config.stash[_FRESH] = os.environ[cache.ENVIRONMENT] = tempfile.mkdtemp(prefix="morphval-cache-")


def pytest_unconfigure(config):
    fresh = config.stash.get(_FRESH, None)
    if fresh is None:
        return
    shutil.rmtree(fresh, ignore_errors=True)
    outer = config.stash[_OUTER]
    if outer is None:
        os.environ.pop(cache.ENVIRONMENT, None)
    else:
        os.environ[cache.ENVIRONMENT] = outer


def module_fixtures(item) -> list[str]:
    """The module-scoped fixtures ``item`` uses."""
    defs = getattr(item, "_fixtureinfo", None)
    return [name for name, chain in (defs.name2fixturedefs.items() if defs else ())
            if chain and chain[-1].scope == "module"]


def pytest_collection_modifyitems(config, items):
    """The tests that use a module-scoped fixture run on one xdist worker
    (``--dist loadgroup``, group: their module): a module fixture is built once in each
    worker that runs a test using it, and the default run's two workers each built the
    slow ones (the sampled-data runs, 8 s; the atlas's sweep) twice over."""
    for item in items:
        if module_fixtures(item) and not item.get_closest_marker("xdist_group"):
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))


@pytest.fixture(autouse=True)
def _registry_left_as_found():
    """Every test leaves ``SYSTEMS`` as it found it (one that registers a user's file asks
    for ``loaded_files`` or ``registered``): a registration left behind would change what
    later tests in the same process see, so that a test would pass or fail by its order."""
    before = dict(S.SYSTEMS)
    yield
    assert dict(S.SYSTEMS) == before, "the test left systems registered or removed"


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture
def registered(classes):
    """The requesting module's ``classes`` (name -> System class) registered for one test,
    ``SYSTEMS`` restored afterwards."""
    saved = dict(S.SYSTEMS)
    for cls in classes.values():
        S.register(cls)
    yield classes
    S.SYSTEMS.clear()
    S.SYSTEMS.update(saved)


@pytest.fixture
def loaded_files():
    """For a test that loads a user's file (``systems.load_file``, ``--system-file``):
    ``SYSTEMS`` and ``sys.modules`` restored afterwards (loading adds to both)."""
    import sys

    saved, modules = dict(S.SYSTEMS), set(sys.modules)
    yield
    S.SYSTEMS.clear()
    S.SYSTEMS.update(saved)
    for name in set(sys.modules) - modules:
        if name.startswith(S.USER_MODULE):
            del sys.modules[name]
