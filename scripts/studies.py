"""Run the growth study of every morphing pair (and both arm families), with plots.

python scripts/studies.py [OUT_DIR]   (default: studies/); resumable: run it again
after an interruption and finished points are kept.
"""
import os
import sys

from morphval import mechanism  # noqa: F401 - provides the described systems to systems.SYSTEMS
from morphval.studies import study
from morphval.systems import SYSTEMS, morphing

out = sys.argv[1] if len(sys.argv) > 1 else "studies"
for name in morphing():
    for family in SYSTEMS[name].family_names():
        doc = study.study(name, family=family, out=out, progress=print)
        study.plot(doc, os.path.join(out, f"{name}_{family}.png"))
        print(f"{name} ({family}): {study.order_sentence(doc)}; "
              f"{study.large_enough_sentence(doc)}")
