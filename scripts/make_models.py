"""Write models/*.xml: every system's MJCF model at default parameters.

Run after changing a generator: python scripts/make_models.py
(tests/test_models.py fails while a checked-in file differs from its generator).
"""
import pathlib

from morphval import mechanism  # noqa: F401 - provides the described systems to systems.SYSTEMS
from morphval.systems import default_models

out = pathlib.Path(__file__).resolve().parent.parent / "models"
out.mkdir(exist_ok=True)
for name, xml in default_models().items():
    (out / name).write_text(xml)
    print(f"wrote models/{name}")
