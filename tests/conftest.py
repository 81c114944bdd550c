import pytest
from hypothesis import HealthCheck, settings

from wbc.model.robot import load_robot

# Hypothesis profiles of the fuzz tests (tests/test_fuzz_inputs.py): "ci", the default, runs a
# few hundred examples per test, derandomized (the same examples every run) and without the
# example database; "long" (pytest --hypothesis-profile=long) runs 10,000 with random seeds.
_SLOW_IS_FINE = [HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.large_base_example]
settings.register_profile(
    "ci",
    max_examples=300,
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=_SLOW_IS_FINE,
    print_blob=True,
)
settings.register_profile(
    "long",
    max_examples=10_000,
    deadline=None,
    database=None,
    suppress_health_check=_SLOW_IS_FINE,
    print_blob=True,
)
settings.load_profile("ci")


@pytest.fixture(scope="session")
def panda():
    return load_robot("panda")
