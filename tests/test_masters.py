"""The closed loop in three masters: the project's fmpy runner, OSP libcosim
(libcosimpy 0.0.6) and Ecos (ecospy 0.7.2), from the packaged FMUs.

libcosim and Ecos couple Jacobi-style (everyone reads the outputs of the
previous communication point); with the fmpy runner in the same coupling the
three agree bit for bit. The runner's default Gauss-Seidel order (controller
before plant) removes one step of delay; the control metrics hold either way."""

import numpy as np
import pytest

from auvsim.masters import MASTERS
from auvsim.metrics import closed_loop_metrics
from auvsim.scenarios import SCENARIOS

CASES = ["nominal", "hydro-0.8"]


@pytest.fixture(scope="module")
def runs(plant_fmu):
    dist = plant_fmu.parent
    out = {}
    for case in CASES:
        system = SCENARIOS[case].build(dist)
        out[case] = {"fmpy-jacobi": system.run(90.0, 0.01, "jacobi"),
                     "fmpy-gauss-seidel": system.run(90.0, 0.01)}
        for name, run in MASTERS.items():
            out[case][name] = run(system, 90.0, 0.01)
    return out


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("master", list(MASTERS))
def test_master_agrees_with_fmpy_in_the_same_coupling(runs, case, master):
    ref, other = runs[case]["fmpy-jacobi"][1:], runs[case][master]
    assert len(ref) == len(other) == 9000
    worst = max(float(np.max(np.abs(ref[c] - other[c]))) for c in other.dtype.names)
    print(case, master, "largest difference", worst)
    assert worst <= 1e-9


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("master", list(MASTERS) + ["fmpy-gauss-seidel"])
def test_control_metrics_hold_in_every_master(runs, case, master):
    m = closed_loop_metrics(runs[case][master])
    print(case, master, m)
    assert m["funnel_breaches"] == 0
    assert m["z_settle_2pct"] <= (45.0 if case == "nominal" else 60.0)
    assert m["z_last_error"] <= (0.005 if case == "nominal" else 0.03)
    assert m["u_settle_2pct"] <= 6.0


def test_coupling_order_difference_is_small_and_documented(runs):
    gs, jac = runs["nominal"]["fmpy-gauss-seidel"], runs["nominal"]["fmpy-jacobi"]
    dz = float(np.max(np.abs(gs["plant.z"] - jac["plant.z"])))
    print("Gauss-Seidel vs Jacobi, nominal: max |dz| =", dz)
    assert 0 < dz < 0.01
