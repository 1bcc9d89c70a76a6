"""AuvController paired with a plant it was not written for: RemusVehicle,
a PythonFMU FMU with other variable and parameter names (built from
python/thirdparty/RemusVehicle.py). The pairing is only a connection table
and a parameter table (auvsim.scenarios.THIRD_PARTY_*), as a user pairing
their own vehicle model would write it."""

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from auvsim.metrics import closed_loop_metrics
from auvsim.scenarios import (SCENARIOS, THIRD_PARTY_ALIASES, THIRD_PARTY_CONNECTIONS,
                              THIRD_PARTY_PARAMETERS, third_party_system)
from auvsim.structure import build_third_party
from fmi_host import Host


@pytest.fixture(scope="module")
def vehicle(tmp_path_factory):
    return build_third_party(tmp_path_factory.mktemp("thirdparty"))


@pytest.fixture(scope="module")
def paired(vehicle, controller_fmu):
    data = third_party_system(controller_fmu, vehicle).run(90.0, 0.01, "gauss-seidel")
    data.dtype.names = [THIRD_PARTY_ALIASES.get(n, n) for n in data.dtype.names]
    return data


def test_the_vehicle_fmu_is_valid_and_every_table_entry_names_a_real_variable(
        vehicle, controller_fmu):
    assert validate_fmu(str(vehicle)) == []
    theirs = {v.name: v for v in read_model_description(str(vehicle)).modelVariables}
    ours = {v.name: v for v in read_model_description(str(controller_fmu)).modelVariables}
    for ours_name, theirs_name in THIRD_PARTY_PARAMETERS.items():
        assert ours[ours_name].causality == "parameter", ours_name
        assert theirs[theirs_name].causality == "parameter", theirs_name
    fmus = {"controller": ours, "vehicle": theirs}
    for connection in THIRD_PARTY_CONNECTIONS:
        source, target = (side.strip().split(".", 1) for side in connection.split("->"))
        assert fmus[source[0]][source[1]].causality == "output", connection
        assert fmus[target[0]][target[1]].causality == "input", connection


def test_the_vehicle_reports_its_start_state_during_initialization(vehicle):
    """A controller reading the plant in initialization mode must see the
    state the plant starts from (u = speed_start), not a zero."""
    host = Host(vehicle)
    try:
        fmu, vr = host.slave("vehicle"), host.vr
        outputs = [vr["forward_speed"], vr["depth"]]
        fmu.setReal([vr["speed_start"], vr["depth_start"]], [1.3, 4.0])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        assert fmu.getReal(outputs) == [1.3, 4.0]
        fmu.exitInitializationMode()
        assert fmu.getReal(outputs) == [1.3, 4.0]
        fmu.terminate()
        fmu.freeInstance()
    finally:
        host.close()


def test_the_controller_drives_the_third_party_vehicle_to_the_paper_targets(paired):
    m = closed_loop_metrics(paired, z_ref=20.0)
    assert m["u_settle_2pct"] <= 6.0
    assert m["z_settle_2pct"] <= 35.0
    assert m["z_final_error"] <= 1e-3
    assert m["funnel_breaches"] == 0
    assert m["funnel_u_closest"] < 1.0 and m["funnel_z_closest"] < 1.0


def test_the_third_party_loop_matches_the_auvplant_loop(paired, plant_fmu):
    """RemusVehicle (Python, RK4 at 1 ms) and AuvPlant (Rust, RK4 at 5 ms)
    implement the same eq. (1), so the two closed loops agree to within
    the integrators' truncation error."""
    ref = SCENARIOS["nominal"].run(plant_fmu.parent)
    assert len(paired) == len(ref)
    for name, tol in (("u", 1e-8), ("w", 1e-8), ("q", 1e-7), ("theta", 1e-8), ("z", 1e-8)):
        err = np.max(np.abs(paired[f"plant.{name}"] - ref[f"plant.{name}"]))
        assert err <= tol, (name, err)
