"""models/ holds every model at default parameters, exactly as the generators write it."""
import pathlib

import mujoco
import pytest

from morphval.systems import default_models

MODELS = pathlib.Path(__file__).resolve().parent.parent / "models"


@pytest.mark.parametrize("name,xml", sorted(default_models().items()))
def test_checked_in_model_matches_its_generator(name, xml):
    path = MODELS / name
    assert path.exists(), f"models/{name} missing: run python scripts/make_models.py"
    assert path.read_text() == xml, f"models/{name} drifted: run python scripts/make_models.py"
    mujoco.MjModel.from_xml_path(str(path))


def test_no_stale_models():
    assert sorted(p.name for p in MODELS.glob("*.xml")) == sorted(default_models())


@pytest.mark.parametrize("name", sorted(default_models()))
def test_model_file_reads_back_with_pymjcf(name):
    """PyMJCF refuses the ``class="/"`` it writes itself; ``mjcf_util.xml`` removes it, so
    that a written model is a file users (and ``derive --mjcf``) can read again."""
    from dm_control import mjcf

    text = (MODELS / name).read_text()
    assert 'class="/"' not in text
    mjcf.from_path(str(MODELS / name))


# the thesis's planar models whose every body has one hinge or slide in a vertical plane
PLANAR = ("cart_pole", "cart_pole_fa", "cart_double_pole", "pendubot", "two_link", "acrobot",
          "three_link")


@pytest.mark.parametrize("name", PLANAR)
def test_planar_model_files_read_as_descriptions(name):
    """A point mass's MuJoCo inertia (1e-12 m L^2, or the 1e-14 kg m^2 floor) is read as 0,
    not refused by the description's 1e-9 kg m^2 bound: the file is checked on the planar
    path, at the cross-check's 1e-9."""
    from morphval.mechanism.from_mjcf import crosscheck_file

    doc = crosscheck_file(str(MODELS / f"{name}.xml"), states=5)
    assert doc["path"] == "planar", doc.get("planar_refusal")
    assert doc["passed"] and doc["mass_matrix_rel_err"] <= 1e-9
