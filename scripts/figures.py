"""Reproduce the thesis's Figures 4.2, 4.4, 4.5, 5.2, 6.2 and 6.3 in MuJoCo.

python scripts/figures.py [OUT_DIR]   (default: figures/)
"""
import os
import sys

from morphval.output import figures

from morphval.studies import scenarios

out = sys.argv[1] if len(sys.argv) > 1 else "figures"
os.makedirs(out, exist_ok=True)
needed = {name for _, curves, _ in figures.FIGURES.values() for name, _, _ in curves}
runs = {}
for name, scenario in scenarios.by_name().items():
    if name in needed:
        print(f"running {name} ...", flush=True)
        verdict, traj = scenarios.run(scenario)
        runs[name] = (scenario, verdict, traj)
for path in figures.draw(runs, out):
    print(f"wrote {path}")
