"""The test suite's own arrangement (``tests/conftest.py``)."""
import pytest

from conftest import module_fixtures


@pytest.fixture(scope="module")
def built_once():
    return object()


def test_tests_sharing_a_module_fixture_run_on_one_worker(request, built_once):
    """Each test that uses a module-scoped fixture (this one too) carries its module's
    xdist group, so that ``--dist loadgroup`` builds the fixture in one worker only."""
    shared = [item for item in request.session.items if module_fixtures(item)]
    assert request.node in shared
    for item in shared:
        groups = {m.args[0] for m in item.iter_markers("xdist_group")}
        assert groups, item.nodeid
    assert {m.args[0] for m in request.node.iter_markers("xdist_group")} == {__name__}
