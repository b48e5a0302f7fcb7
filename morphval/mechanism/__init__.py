"""Any mechanism in a vertical plane (or turning on a turntable), from a description to
the full-form checks.

``description`` states a multibody tree (parameters with pint units, links and
point masses, hinges, slides, rolling balls and turntables, actuators);
``derive`` gives its M, C q' + G and B by Lagrange; ``mjcf`` its MuJoCo model;
``system.described`` makes it a ``System`` with every form (``dimensions``: the
Buckingham groups; ``limit``: the morph as a length grows) that ``checks.crosscheck``
can hold against MuJoCo; ``from_mjcf`` reads an existing MJCF into a description;
``summary`` is ``morphval derive``; ``examples`` describes the thesis's seven
systems and four more; ``beyond`` holds the systems beyond the thesis built from
them, which join ``systems.SYSTEMS`` (on first need) when this package is imported.
Importing it costs nothing more: the names below load with their module on first use
(PEP 562), so the command line, which imports it for its registry, starts as fast.
"""
import importlib

from ..systems import provide

provide(f"{__name__}.beyond")

#: name -> the module that defines it
_EXPORTS = {**dict.fromkeys(("DIRECTIONS", "WORLD", "Actuator", "Ball", "Free", "Hinge", "Link",
                             "Mechanism", "Parameter", "PointMass", "Roll", "Slide", "Turntable"),
                            "description"),
            **dict.fromkeys(("DescribedSystem", "as_system", "described", "growth"), "system")}


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = sorted(_EXPORTS)
