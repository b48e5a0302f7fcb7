"""Every system morphval knows, found rather than listed.

A system is a ``System`` subclass with a ``name``. The thesis's seven live one
per module in this package and are found by looking through its modules, the
way dm_control's suite finds its domains: adding a module adds a system, with
no table to edit. Systems defined in a layer above this one join through
``provide`` (``morphval.mechanism`` provides its described systems when it is
imported; this package never imports a layer above it), and a user's own file
through ``load_file`` (the command line's ``--system-file``), after which every
command and function that takes a system name knows its systems too.
"""
from __future__ import annotations

import difflib
import importlib
import importlib.util
import inspect
import os
import pkgutil
import sys

from .base import FORMS, BasinSettings, Framing, GrowthFamily, ParameterError, System
from .mjcf_util import xml
from ..errors import InputError

class _Registry(dict):
    """name -> System subclass. The systems of the packages given to ``provide`` join on
    first need: when a name is not found among the rest, or all are asked for."""

    _pending: list[str] = []

    def _complete_it(self):
        while self._pending:
            _discover(self._pending.pop(0))

    def __contains__(self, name):
        if not dict.__contains__(self, name):
            self._complete_it()
        return dict.__contains__(self, name)

    def __getitem__(self, name):
        if not dict.__contains__(self, name):
            self._complete_it()
        return dict.__getitem__(self, name)

    def get(self, name, default=None):
        return self[name] if name in self else default

    def __iter__(self):
        self._complete_it()
        return dict.__iter__(self)

    def __len__(self):
        self._complete_it()
        return dict.__len__(self)

    def keys(self):
        self._complete_it()
        return dict.keys(self)

    def values(self):
        self._complete_it()
        return dict.values(self)

    def items(self):
        self._complete_it()
        return dict.items(self)


#: name -> System subclass: the package's systems in thesis order, then loaded ones
SYSTEMS: dict[str, type[System]] = _Registry()


def register(cls: type[System]) -> type[System]:
    """Make ``cls`` known by its name (its target too); returns it, so it can decorate."""
    if not (inspect.isclass(cls) and issubclass(cls, System) and cls.name):
        raise InputError("system", f"{cls!r} is not a System subclass with a name")
    known = dict.get(SYSTEMS, cls.name)
    if known is not None and known is not cls and known.__module__ != cls.__module__:
        raise InputError("system", f"the name {cls.name!r} is taken by {known.__module__}.{known.__name__}")
    SYSTEMS[cls.name] = cls
    if cls.target is not None and not dict.__contains__(SYSTEMS, cls.target.name):
        register(cls.target)
    return cls


#: the packages given to ``provide``, in order (``distributed`` replays them on its workers)
PROVIDED: list[str] = []


def provide(package: str) -> None:
    """Make the systems of ``package`` (a layer above this one, which calls this when it
    is imported) known on first need: its modules are imported, and their systems
    registered, only when a name is not found among the rest or all are asked for."""
    if package not in PROVIDED:
        PROVIDED.append(package)
        _Registry._pending.append(package)


def _ours(cls) -> bool:
    """Whether ``cls`` is one of the package's systems (not loaded from a user's file)."""
    return cls.__module__.startswith("morphval.")


def systems_in(module) -> list[type[System]]:
    """The named System subclasses a module defines (not those it imports)."""
    return [obj for obj in vars(module).values()
            if inspect.isclass(obj) and issubclass(obj, System) and obj.name
            and obj.__module__ == module.__name__]


def _discover(package: str = __name__) -> None:
    """Register the systems of ``package``'s modules (not of its subpackages), the
    package's own (here and provided) kept in thesis (section) order ahead of any loaded
    from a file."""
    found = []
    for info in pkgutil.iter_modules(importlib.import_module(package).__path__):
        if not info.ispkg:
            found += systems_in(importlib.import_module(f"{package}.{info.name}"))
    for cls in sorted(found, key=lambda c: tuple(int(s) for s in c.section.split("."))):
        register(cls)
    ours = [c for c in dict.values(SYSTEMS) if _ours(c)]
    ours.sort(key=lambda c: tuple(int(s) for s in c.section.split(".")))
    theirs = [c for c in dict.values(SYSTEMS) if c not in ours]
    dict.clear(SYSTEMS)
    dict.update(SYSTEMS, {c.name: c for c in ours + theirs})


#: the prefix of the module name ``load_file`` gives a file (then its file's stem)
USER_MODULE = "morphval_user_"


def load_file(path: str) -> list[type[System]]:
    """Import the Python file ``path`` and register the systems it defines.

    The file is an ordinary module: it imports ``morphval.systems.base`` (and
    may import any package system to build on) and defines one or more
    ``System`` subclasses with a ``name``. Returns them in definition order.
    """
    path = os.fspath(path)
    if not (path.endswith(".py") and os.path.isfile(path)):
        raise InputError("--system-file", f"must be an existing .py file, got {path!r}")
    name = USER_MODULE + os.path.splitext(os.path.basename(os.path.abspath(path)))[0]
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    found = systems_in(module)
    if not found:
        raise InputError("--system-file", f"{path} defines no System subclass with a name")
    for cls in found:
        register(cls)
    return found


def lookup(name: str) -> type[System]:
    """The System subclass called ``name``, or a ValueError suggesting the closest."""
    if name in SYSTEMS:
        return SYSTEMS[name]
    close = difflib.get_close_matches(str(name), SYSTEMS, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise InputError("system", f"unknown system {name!r}{hint} (known: {', '.join(SYSTEMS)})")


def get(name: str, **params) -> System:
    """The system ``name`` with parameters ``params`` (others at their defaults)."""
    cls = lookup(name)
    unknown = set(params) - set(cls.Params.names())
    if unknown:
        raise ParameterError(sorted(unknown)[0],
                             f"unknown for {name}; known: {', '.join(cls.Params.names())}")
    return cls(**params)


def morphing() -> list[str]:
    """The names of the systems that morph (those with a target)."""
    return [name for name, cls in SYSTEMS.items() if cls.target is not None]


def default_models() -> dict[str, str]:
    """File name -> MJCF text of every package system and variant at default parameters
    (``models/``)."""
    models = {}
    for name, cls in SYSTEMS.items():
        if not _ours(cls):
            continue
        for variant in cls.variants:
            suffix = "" if variant == "joint" else f"_{variant}"
            models[f"{name}{suffix}.xml"] = xml(cls().mjcf(variant))
    return models


_discover()

__all__ = ["FORMS", "PROVIDED", "SYSTEMS", "BasinSettings", "Framing", "GrowthFamily",
           "ParameterError", "System", "default_models", "get", "load_file", "lookup", "morphing",
           "provide", "register"]
