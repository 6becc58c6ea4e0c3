"""Test-session setup: single-threaded BLAS/OpenMP before numpy and exudyn load; the built FMU shared by the FMU tests."""

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import pytest  # noqa: E402


@pytest.fixture(scope="session")
def fmu_file():
    """The FlexArmHorizontal.fmu built once per test session."""
    from fmu.driver import built_fmu

    return built_fmu()


@pytest.fixture(scope="session")
def unzipped(fmu_file, tmp_path_factory):
    """That FMU extracted once (read-only use)."""
    from fmpy import extract

    return extract(str(fmu_file), str(tmp_path_factory.mktemp("fmu")))


@pytest.fixture(scope="session")
def interplane_fe():
    """The exudyn 3-D arm's inter-plane case, run once per session (about 30 s) and shared by the two tests that
    read it (tests/test_arm3d_fe.py against the model, tests/test_fe_arm3d.py for the witness's own checks):
    theta2 = 90 deg, theta3 = 0, joint 1 spun up to 1 rad/s in 2 s, then theta3 0 -> 60 deg in 1 s from t = 2 s,
    4 s, 32 elements per link, 0.5 ms, the witness's default section data (flexarm/validation/arm3d_fe.py's case)."""
    import math

    pytest.importorskip("exudyn")
    from fe_reference.arm3d import Prescribed, SpinUp, simulate_arm3d
    from fe_reference.slew import Slew
    from modal import ArmParameters

    return simulate_arm3d(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, joint1=Prescribed(SpinUp(1.0, 2.0)),
                          joint3=Prescribed(Slew(math.radians(60.0), 1.0, start=2.0)), t_end=4.0, step=5.0e-4,
                          elements_per_link=32)
