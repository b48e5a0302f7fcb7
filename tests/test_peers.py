"""``morphval.peers``: each present peer runs the same closed loop as morphval's matching
path; an absent one is reported skipped; the document is JSON. No timing assertions."""
import importlib
import json
import math
import sys

import pytest

from morphval import peers

DURATION = 2.0

#: (peer, module, tolerance on max |x|, |theta| difference). Measured over 2 s: 0
#: (identical) for python_control and scipy (the same DOP853 steps at the same tolerances
#: on the same field) and for dm_control (the same mj_step on the same model); 1e-12
#: leaves room for another numpy/scipy build's last bits. drake: 8.0e-11 in x, 3.6e-11 in
#: theta (RK5 at 1e-12 against DOP853 at rtol 1e-11; 2.7e-10 over 60 s): 1e-9, 12x.
CASES = [("python_control", "control", 1e-12), ("scipy", "scipy.integrate", 1e-12),
         ("dm_control", "dm_control.mujoco", 1e-12), ("drake", "pydrake.all", 1e-9)]


def _quiet(message):
    pass


@pytest.fixture(scope="module")
def doc():
    return peers.run(duration=DURATION, repeats=1, progress=_quiet, held=False)


@pytest.mark.parametrize("name, module, tol", CASES, ids=[c[0] for c in CASES])
def test_present_peer_agrees(doc, name, module, tol):
    pytest.importorskip(module)
    p = doc["peers"][name]
    assert p["skipped"] is None
    assert p["compared_with"] == peers.COMPARED_WITH[name]
    expected = round(DURATION / 1e-3) + 1 if name == "dm_control" else round(DURATION / 1e-2) + 1
    assert p["difference"]["samples"] == expected  # every reference sample is compared
    assert p["agreement"] <= tol, p["difference"]
    assert p["seconds"] > 0 and math.isfinite(p["ratio"])


def test_drake_reports_its_mjcf_warnings(doc):
    pytest.importorskip("pydrake.all")
    warnings = " ".join(doc["peers"]["drake"]["mjcf_warnings"])
    assert "timestep" in warnings and "integrator" in warnings  # ignored, continuous plant


@pytest.mark.parametrize("name", peers.PEERS)
def test_absent_peer_is_skipped(monkeypatch, name):
    # morphval builds the task's model with dm_control.mjcf (a dependency of its own, which
    # imports dm_control.mujoco when first imported): import it before hiding the peer's
    # module, so that only the peer's import fails, whichever tests ran before this one
    importlib.import_module("dm_control.mjcf")
    monkeypatch.setitem(sys.modules, peers.MODULES[name], None)
    d = peers.run(duration=0.05, repeats=1, progress=_quiet, peers=(name,), held=False)
    assert d["peers"][name] == {"skipped": d["peers"][name]["skipped"]}
    assert "not importable" in d["peers"][name]["skipped"]
    json.dumps(d)
    assert f"{name:<16}skipped: " in peers.table(d)


def test_document_is_json_and_tabulates(doc):
    text = json.dumps(doc, allow_nan=False)
    assert json.loads(text) == doc
    assert isinstance(doc["morphval"]["mujoco_seconds"], float)
    rows = peers.table(doc).splitlines()
    for name in peers.PEERS:
        assert sum(row.startswith(name) for row in rows) == 1
