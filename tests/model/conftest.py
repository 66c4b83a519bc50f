import mujoco
import pytest

from musclewalk.model.assets import MODELS
from musclewalk.model.osim import read_osim


@pytest.fixture(scope="session")
def osim3d():
    return read_osim(MODELS["gait14dof22musc"][1])


@pytest.fixture(scope="session")
def model3d():
    return mujoco.MjModel.from_xml_path(str(MODELS["gait14dof22musc"][0]))


@pytest.fixture(scope="session")
def model2d():
    return mujoco.MjModel.from_xml_path(str(MODELS["gait14dof22musc_planar"][0]))
