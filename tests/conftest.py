import pytest


@pytest.fixture(scope="session")
def fmu_path():
    """The built-in FMI 2.0 plant, built on demand (cached by source hash)."""
    from fmu_plant.build import builtin_fmu

    return builtin_fmu()
