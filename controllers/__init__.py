"""Control laws, pure numpy: u = f(t, q, q') (see ``controllers.base``).

One way to build every law: ``make(name, system, form, gains=None, **options)``
returns the law ``name`` for a morphval ``System`` in one form of its
equations (``full``, ``dimensionless`` or ``morphed``); ``name=None`` is the
system's ``default_controller``. A law module registers its factories where
it defines them (``@register(system_name, law_name)``); this package finds its
modules by looking through them, so a new module adds its laws with no list to
edit, and a user's system file can register laws for its own systems the same
way. Importing this package imports numpy and morphval's equations, never
MuJoCo or dm_control.
"""
from __future__ import annotations

import difflib
import importlib
import pkgutil
from typing import Callable

from morphval.errors import InputError

from .base import Controller, ControllerSingularity

#: (system name, law name) -> factory(system, form, gains=None, **options) -> Controller
_REGISTRY: dict[tuple[str, str], Callable] = {}
#: law name -> (factory, serves(System subclass) -> bool): laws for any system
_ANY: dict[str, tuple[Callable, Callable]] = {}
#: ``register(ANY, name)``: a law written for every system (e.g. ``lqr``)
ANY = None


def register(system: str | None, name: str, *, serves=None):
    """Decorate ``factory(system, form, gains=None, **options) -> Controller``: the law
    ``name`` of the system called ``system``, or, when ``system`` is ``ANY``, of every
    system class for which ``serves(cls)`` is true (None: every one), judged by what the
    system declares, never by its name (a system's own law of that name comes first)."""
    def decorate(factory):
        if system is ANY:
            _ANY[name] = (factory, serves or (lambda cls: True))
        else:
            _REGISTRY[(system, name)] = factory
        return factory
    return decorate


def _factory(system, name: str):
    """The factory of law ``name`` for ``system`` (a System subclass, or the name of a
    known one), or None."""
    key = system if isinstance(system, str) else system.name
    if (key, name) in _REGISTRY:
        return _REGISTRY[(key, name)]
    factory, serves = _ANY.get(name, (None, None))
    if factory is None:
        return None
    if isinstance(system, str):
        from morphval.systems import SYSTEMS

        system = SYSTEMS.get(system)
    return factory if system is not None and serves(system) else None


def available(system: str) -> list[str]:
    """The names of the laws registered for the system called ``system``."""
    return sorted({n for s, n in _REGISTRY if s == system}
                  | {n for n in _ANY if _factory(system, n) is not None})


def registered() -> list[tuple[str, str]]:
    """Every (system name, law name) registered, the laws for any system once per
    known system (``morphval.systems.SYSTEMS``)."""
    from morphval.systems import SYSTEMS

    return sorted(set(_REGISTRY) | {(s, n) for s in SYSTEMS for n in _ANY
                                    if _factory(s, n) is not None})


def make(name: str | None, system, form: str = "full", gains=None, **options) -> Controller:
    """The law ``name`` (None: ``system.default_controller``) for ``system`` in ``form``.

    ``gains``: the law's gain object (None: the thesis's); ``options``: what the
    law's factory takes besides (e.g. ``family`` for a morphed law, ``load``
    for the two-link arm's). The returned law's ``name`` is the name it was
    built by, so a trajectory always says which law ran.
    """
    name = system.default_controller if name is None else name
    if name is None:
        raise InputError("controller", f"{system.name} has no default control law; known: "
                         f"{', '.join(available(system.name)) or 'none'}")
    factory = _factory(type(system), name)
    if factory is None:
        known = available(system.name)
        close = difflib.get_close_matches(str(name), known, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise InputError("controller", f"unknown controller {name!r} for {system.name}{hint} "
                         f"(known: {', '.join(known) or 'none'})")
    law = factory(system, form, gains, **options)
    law.name = name
    return law


def _discover() -> None:
    for info in pkgutil.iter_modules(__path__):
        if info.name != "base":
            importlib.import_module(f"{__name__}.{info.name}")


_discover()

__all__ = ["ANY", "Controller", "ControllerSingularity", "available", "make", "register",
           "registered"]
