"""Any mechanism in a vertical plane (or turning on a turntable), from a description to
the full-form checks.

``description`` states a multibody tree (parameters with pint units, links and
point masses, hinges, slides, rolling balls and turntables, actuators);
``derive`` gives its M, C q' + G and B by Lagrange; ``mjcf`` its MuJoCo model;
``system.described`` makes it a ``System`` with every form (``dimensions``: the
Buckingham groups; ``limit``: the morph as a length grows) that ``checks.crosscheck``
can hold against MuJoCo; ``from_mjcf`` reads an existing MJCF into a description;
``summary`` is ``morphval derive``; ``examples`` describes the thesis's seven
systems and four more; ``described`` holds the systems beyond the thesis built from
them, which join ``systems.SYSTEMS`` (on first need) when this package is imported.
"""
from ..systems import provide
from .description import (DIRECTIONS, WORLD, Actuator, Hinge, Link, Mechanism, Parameter,
                          PointMass, Roll, Slide, Turntable)
from .system import DescribedSystem, as_system, described, growth

provide(f"{__name__}.described")

__all__ = ["DIRECTIONS", "WORLD", "Actuator", "DescribedSystem", "Hinge", "Link", "Mechanism",
           "Parameter", "PointMass", "Roll", "Slide", "Turntable", "as_system", "described",
           "growth"]
