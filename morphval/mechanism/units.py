"""Units and dimensions of a mechanism's parameters and expressions, by pint.

Every parameter carries a pint unit; a value a description gives (a link's
length, a body's mass, a hinge's zero angle) must have its kind's dimension,
found by evaluating the expression on pint quantities. Units must be coherent
SI (1 unit = 1 base unit: ``m``, ``kg``, ``kg m^2``, ``N m``, ``m/s^2``, ``rad``),
since the equations and the MuJoCo model are written in SI numbers.
"""
from __future__ import annotations

import functools
import math

from ..errors import InputError

#: the kinds of value a description gives, by a unit of that dimension
KINDS = {"length": "m", "mass": "kg", "inertia": "kg m^2", "angle": "rad",
         "acceleration": "m/s^2", "force": "N", "torque": "N m", "number": "",
         "hinge damping": "N m s", "slide damping": "N s/m",
         "hinge stiffness": "N m", "slide stiffness": "N/m"}


@functools.lru_cache(maxsize=1)
def registry():
    """The one pint registry (imported on first use; its parsed definitions cached in the
    user's cache folder by pint, which takes a tenth of the time to load)."""
    import pint

    return pint.UnitRegistry(cache_folder=":auto:")


def parse_unit(name: str, unit) -> object:
    """``unit`` as a pint Unit: a known, coherent SI unit (else InputError naming ``name``)."""
    if not isinstance(unit, str) or not unit.strip():
        raise InputError(name, f"unit must be a pint unit string such as 'm' or 'kg m^2', got {unit!r}")
    ureg = registry()
    try:
        quantity = ureg.Quantity(1.0, unit)
    except Exception as exc:  # pint raises several types for an unparsable unit
        raise InputError(name, f"unknown unit {unit!r} ({type(exc).__name__}: {exc})") from None
    factor = quantity.to_base_units().magnitude
    if not math.isclose(factor, 1.0, rel_tol=1e-12):
        raise InputError(name, f"unit {unit!r} is not coherent SI (1 {unit} = {factor:g} "
                         f"{quantity.to_base_units().units:~}); give it in SI base units")
    return quantity.units


def dimension(value) -> object:
    """The pint dimensionality of a number or quantity."""
    ureg = registry()
    return ureg.Quantity(value).dimensionality if not hasattr(value, "dimensionality") \
        else value.dimensionality


def kind_dimension(kind: str):
    return registry().Quantity(1.0, KINDS[kind]).dimensionality


def check_kind(name: str, value, kind: str) -> float:
    """The SI magnitude of a pint quantity (or number) ``value`` of ``kind`` (else InputError)."""
    want = kind_dimension(kind)
    got = dimension(value)
    if got != want:
        shown = "dimensionless" if not got else str(got)
        article = "an" if kind[0] in "aeiou" else "a"
        raise InputError(name, f"must be {article} {kind} ({KINDS[kind]}, dimension {want or 'none'}), "
                         f"got dimension {shown}")
    return float(value.to_base_units().magnitude) if hasattr(value, "to_base_units") else float(value)
