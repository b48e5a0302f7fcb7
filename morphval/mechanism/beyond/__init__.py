"""The systems beyond the thesis (its section 7.2), each written as a mechanism
description whose equations, groups and morph are derived (``mechanism.system``).

Deriving them needs pint and sympy, so this package is imported only when a
command needs every system or one of these by name (``morphval.mechanism`` gives it
to ``systems.provide``, and ``systems.SYSTEMS`` loads it then): the thesis's seven
load without it.
"""
