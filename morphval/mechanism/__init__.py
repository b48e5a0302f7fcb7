"""Any planar mechanism, from a description to the full-form checks.

``description`` states a planar multibody tree (parameters with pint units,
links and point masses, hinges and slides, actuators); ``derive`` gives its
M, C q' + G and B by Lagrange; ``mjcf`` its MuJoCo model; ``system.as_system``
makes it a ``System`` that ``checks.crosscheck`` can hold the two against.
"""
from .description import (DIRECTIONS, WORLD, Actuator, Hinge, Link, Mechanism, Parameter,
                          PointMass, Slide)
from .system import DescribedSystem, as_system

__all__ = ["DIRECTIONS", "WORLD", "Actuator", "DescribedSystem", "Hinge", "Link", "Mechanism",
           "Parameter", "PointMass", "Slide", "as_system"]
