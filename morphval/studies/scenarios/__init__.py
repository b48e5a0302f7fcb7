"""The thesis's scenarios, one module per chapter, found by looking through this
package: each module's ``scenarios()`` lists its own (``studies.scenario`` runs
and judges them)."""
from __future__ import annotations

import importlib
import pkgutil

from ..scenario import Scenario, run, table, verdict


def all_scenarios() -> list[Scenario]:
    """Every chapter's scenarios, in chapter order."""
    out = []
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        out += importlib.import_module(f"{__name__}.{info.name}").scenarios()
    return out


def by_name() -> dict[str, Scenario]:
    return {s.name: s for s in all_scenarios()}


__all__ = ["Scenario", "all_scenarios", "by_name", "run", "table", "verdict"]
