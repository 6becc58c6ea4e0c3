"""Test-session setup: single-threaded BLAS/OpenMP before numpy and exudyn load; the built FMU shared by the FMU tests."""

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import pytest  # noqa: E402


@pytest.fixture(scope="session")
def fmu_file():
    """The FlexArmHorizontal.fmu built once per test session."""
    from fmu.testing import built_fmu

    return built_fmu()


@pytest.fixture(scope="session")
def unzipped(fmu_file, tmp_path_factory):
    """That FMU extracted once (read-only use)."""
    from fmpy import extract

    return extract(str(fmu_file), str(tmp_path_factory.mktemp("fmu")))
