"""Each layer of the package imports only those below it (README, "Layout").

The order is read from the README's layout block, so the list people read is the one
held: every module of the package belongs to a layer, no module imports one of a layer
above its own (lazy imports inside functions too), and importing a whole layer (in one
fresh process, lowest layer first; the registry asked for every system) loads nothing
above it. The
described systems live above ``systems`` and join its registry through
``systems.provide``: all thirteen are there once ``morphval.mechanism`` is imported.
"""
import ast
import json
import pathlib
import re
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).parents[1]
PACKAGE = ROOT / "morphval"


def readme_layers() -> list[list[str]]:
    """The layers, lowest first, each a list of top-level names (``systems``, ``cli``)."""
    text = (ROOT / "README.md").read_text()
    block = text.split("## Layout", 1)[1].split("```", 2)[1]
    layers = []
    for line in block.splitlines():
        if line.startswith("morphval/"):
            head = re.match(r"morphval/[\w/.]+(, [\w.]+)*", line).group()
            layers.append([re.sub(r"(/|\.py)$", "", n.strip().removeprefix("morphval/"))
                           for n in head.split(",")])
    return layers


LAYERS = readme_layers()
LEVEL = {name: i for i, layer in enumerate(LAYERS) for name in layer}


def modules():
    """(dotted name, path) of every module of the package."""
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        yield ".".join(parts[:-1] if parts[-1] == "__init__" else parts), path


def imported(name: str, path: pathlib.Path) -> set[str]:
    """The package's modules that the module imports anywhere in its text."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([node.module] if node.module else []))
            found |= {base} if node.module else {f"{base}.{a.name}" for a in node.names}
    return {m for m in found if m.startswith("morphval.")}


def level(module: str) -> int:
    return LEVEL[module.split(".")[1]]


def test_the_readme_places_every_module_in_a_layer():
    assert len(LAYERS) >= 8, LAYERS  # the parse found the block
    tops = {name.split(".")[1] for name, _ in modules() if name != "morphval"}
    assert tops <= set(LEVEL), f"not in the README's layout: {sorted(tops - set(LEVEL))}"


def test_no_module_imports_a_layer_above_its_own():
    upward = [f"{name} imports {other}" for name, path in modules() if name != "morphval"
              for other in sorted(imported(name, path)) if level(other) > level(name)]
    assert not upward, upward


def _fresh(code: str) -> str:
    """The last line ``code`` prints in a fresh Python process, which must succeed."""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout.splitlines()[-1]


@pytest.fixture(scope="module")
def loaded_by_layer() -> dict[str, list[str]]:
    """For each layer (by its first name): the top-level names of the package's modules
    loaded in one fresh process once it has imported every module of that layer and of
    each layer below (lowest first, a layer at a time), asking the registry (if it
    loaded) for every system after each. Imports only accumulate, so what a layer's
    step added beyond the step before is what importing it loads, and a layer that
    loaded one above itself shows at its own step: one process tells what ten fresh
    ones, a layer each, would."""
    steps = [[name for name, _ in modules() if name.split(".")[1:2] and name.split(".")[1] in layer]
             for layer in LAYERS[:-1]]
    code = ("import importlib, json, sys\n"
            "seen = []\n"
            f"for names in {steps!r}:\n"
            "    for name in names:\n"
            "        importlib.import_module(name)\n"
            "    if 'morphval.systems' in sys.modules:\n"
            "        list(sys.modules['morphval.systems'].SYSTEMS)\n"
            "    seen.append(sorted({m.split('.')[1] for m in sys.modules "
            "if m.startswith('morphval.')}))\n"
            "print(json.dumps(seen))\n")
    return {layer[0]: seen for layer, seen in zip(LAYERS[:-1], json.loads(_fresh(code)))}


@pytest.mark.parametrize("layer", LAYERS[:-1], ids=lambda layer: layer[0])
def test_importing_a_layer_loads_no_layer_above_it(layer, loaded_by_layer):
    above = {name for higher in LAYERS[LAYERS.index(layer) + 1:] for name in higher}
    loaded = set(loaded_by_layer[layer[0]]) & above
    assert not loaded, f"importing {layer} loaded {sorted(loaded)}"


def test_the_registry_holds_the_thesis_systems_and_the_described_ones():
    code = ("import json\n"
            "from morphval import systems\n"
            "alone = list(systems.SYSTEMS)\n"
            "from morphval import mechanism\n"
            "every = {n: c.__module__ for n, c in systems.SYSTEMS.items()}\n"
            "assert callable(mechanism.described)  # the function, not a subpackage's name\n"
            "print(json.dumps([alone, every]))\n")
    alone, every = json.loads(_fresh(code))
    # the thesis's seven, section 7.2's three and the three spatial morphs, with targets
    assert len(every) == 19, every
    assert list(every)[:len(alone)] == alone  # the thesis's systems first, in their order
    assert all(every[n].startswith("morphval.systems.") for n in alone)
    assert all(every[n].startswith("morphval.mechanism.beyond.")
               for n in set(every) - set(alone)), every
    assert len(alone) == 7


def test_a_dask_worker_knows_the_provided_systems():
    """A worker imports only what unpickling its job names (``studies``, not
    ``mechanism``): ``distributed`` replays what this process was provided."""
    code = ("from morphval import distributed, systems\n"
            "try:\n"
            "    systems.lookup('acrobot')\n"
            "    raise SystemExit('known before it was provided')\n"
            "except ValueError:\n"
            "    pass\n"
            "cls = distributed._run_shipped(systems.lookup, ['morphval.mechanism.beyond'], [], "
            "'acrobot')\n"
            "print(cls.__module__)\n")
    assert _fresh(code) == "morphval.mechanism.beyond.acrobot"
