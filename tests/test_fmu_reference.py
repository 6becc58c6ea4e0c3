"""The built FMU against its reference files (FMI cross-check layout, fmu/reference/FlexArmHorizontal/)."""

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.util import validate_result

from fmu.reference import OUTPUT_COLUMNS, REFERENCE_DIR, read_reference, reference_outputs
from fmu.driver import built_fmu, run_libcosim
from modal import ArmParameters


@pytest.fixture(scope="module")
def ref():
    return read_reference(REFERENCE_DIR)


def test_reference_files_are_complete(ref):
    names = {p.name for p in REFERENCE_DIR.iterdir()}
    assert {"README.md", "FlexArmHorizontal_in.csv", "FlexArmHorizontal_ref.csv", "FlexArmHorizontal_ref.opt",
            "FlexArmHorizontal_start_values.json"} <= names
    assert ref["reference"].dtype.names == ("time",) + OUTPUT_COLUMNS


def test_stored_reference_is_the_closed_form_solution(ref):
    """The stored files are not stale: recomputing the closed form gives the same numbers."""
    params = ArmParameters(**{k: ref["start_values"][k] for k in ArmParameters.field_names()})
    fresh = reference_outputs(params)
    for c in OUTPUT_COLUMNS:
        assert np.abs(fresh[c] - ref["reference"][c]).max() <= 1e-12 * np.abs(fresh[c]).max(), c


def _compare(result, reference):
    for c in OUTPUT_COLUMNS:
        peak = np.abs(reference[c]).max()
        assert np.abs(result[c] - reference[c]).max() <= 1e-9 * peak, c


def test_simulate_fmu_reproduces_the_reference(ref):
    opts = ref["options"]
    res = simulate_fmu(str(built_fmu()), start_time=opts["StartTime"], stop_time=opts["StopTime"],
                       output_interval=opts["StepSize"], input=ref["inputs"], start_values=ref["start_values"],
                       output=list(OUTPUT_COLUMNS))
    reference = ref["reference"]
    t = reference["time"]
    idx = np.searchsorted(res["time"], t - 1e-9, side="left")
    assert np.allclose(res["time"][idx], t, rtol=0, atol=1e-9)
    _compare(res[idx], reference)
    assert validate_result(res, reference) == 0  # fmpy's cross-check band test


def test_libcosim_reproduces_the_reference(ref):
    opts = ref["options"]
    n = int(round((opts["StopTime"] - opts["StartTime"]) / opts["StepSize"]))
    _, Y = run_libcosim(built_fmu(), start_values=ref["start_values"], dt=opts["StepSize"], n_steps=n,
                        outputs=list(OUTPUT_COLUMNS), table=ref["inputs"])
    got = np.zeros(n, dtype=ref["reference"].dtype)
    for k, c in enumerate(OUTPUT_COLUMNS):
        got[c] = Y[1:, k]
    _compare(got, ref["reference"][1:])
