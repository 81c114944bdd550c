import pytest

from wbc.robot import load_robot


@pytest.fixture(scope="session")
def panda():
    return load_robot("panda")
