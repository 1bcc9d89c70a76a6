"""The closed loop AuvController -> AuvPlant through fmpy (the project's
runner, 10 ms communication step, default parameters, observer on):
every metric of docs/controller.md §12, asserted from the FMUs' outputs, and the paper's
printed forms failing as docs/controller.md says."""

import math

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from auvsim.metrics import closed_loop_metrics
from auvsim.scenarios import SCENARIOS

DEG = math.pi / 180
ROBUST = ["disturbed", "hydro-0.8", "hydro-1.2", "all-0.8", "all-1.2"]


@pytest.fixture(scope="session")
def runs(plant_fmu, controller_fmu):
    dist = plant_fmu.parent
    cache = {}

    def run(name, coupling="gauss-seidel"):
        key = (name, coupling)
        if key not in cache:
            sc = SCENARIOS[name]
            data = sc.run(dist, coupling)
            cache[key] = (data, closed_loop_metrics(data, z_ref=sc.z_target))
        return cache[key]
    return run


def test_controller_validates_and_declares_its_structure(controller_fmu):
    assert validate_fmu(str(controller_fmu)) == []
    md = read_model_description(str(controller_fmu))
    assert md.coSimulation.modelIdentifier == "AuvController"
    assert md.coSimulation.canHandleVariableCommunicationStepSize
    outputs = {o.variable.name: o.dependencies for o in md.outputs}
    assert {"F_P", "delta", "w_hat", "q_hat", "theta_hat", "z_dot_hat", "e_u", "funnel_u", "e_z",
            "funnel_z"} <= set(outputs)
    assert all(d == [] for d in outputs.values()), "no direct feedthrough at a communication point"
    # Initial outputs declare what they are computed from (checked against
    # the code in test_dependencies.py): the commands from the references,
    # the estimates from their measurements only.
    initial = {u.variable.name: {d.name for d in u.dependencies} for u in md.initialUnknowns}
    assert {"u", "z", "u_ref", "z_ref", "z_ref_dot", "z_ref_ddot"} <= initial["F_P"]
    assert initial["u_hat"] == {"u"} and initial["z_hat"] == {"z"}
    assert "theta_meas" in initial["theta_hat"] and "z_ref" not in initial["theta_hat"]
    v = {x.name: x for x in md.modelVariables}
    assert [v[n].causality for n in ("u", "z", "u_ref", "z_ref", "z_ref_dot", "z_ref_ddot",
                                     "theta_meas", "q_meas")] == ["input"] * 8
    assert float(v["u_ref"].start) == 2.0 and float(v["z_ref"].start) == 20.0
    assert float(v["M_wabsw"].start) == -3.18, "internal model defaults to Table 1"


def test_nominal_meets_the_issue_metrics(runs, controller_fmu):
    data, m = runs("nominal")
    print("nominal", m)
    # The paper's transient (its Figure 2): with ideal sensors the speed
    # loop takes k_u_exact (1.7 s; 4.5 s with the sampled sensors' k_u,
    # which keeps the DVL's noise from the thrust).
    assert m["u_settle_2pct"] <= 2.0, m
    assert m["z_settle_2pct"] <= 45.0
    assert m["z_overshoot"] <= 0.02
    assert m["z_final_error"] <= 0.005
    assert m["funnel_breaches"] == 0
    assert m["funnel_u_closest"] < 1.0 and m["funnel_z_closest"] < 1.0
    variables = {x.name: x for x in read_model_description(str(controller_fmu)).modelVariables}
    assert m["delta_peak_deg"] * DEG <= float(variables["delta_max"].start) + 1e-12
    # w, theta, q settle: constant over the last 20 s to small tolerances
    t = data["time"]
    tail = t >= 70
    for name, tol in (("w", 1e-4), ("theta", 1e-4), ("q", 1e-4)):
        x = data[f"plant.{name}"][tail]
        assert x.max() - x.min() < tol, name


def test_observer_errors_after_five_seconds(runs):
    _, m = runs("nominal")
    assert m["obs_theta_err_deg"] <= 1.0
    assert m["obs_q_err_degps"] <= 1.5
    assert m["obs_w_err"] <= 0.03


@pytest.mark.parametrize("name", ROBUST)
def test_robustness_case_settles_inside_its_funnels(runs, name):
    _, m = runs(name)
    print(name, m)
    assert m["z_settle_2pct"] <= 60.0
    assert m["z_last_error"] <= 0.03
    assert m["funnel_breaches"] == 0
    assert m["funnel_u_closest"] < 1.0 and m["funnel_z_closest"] < 1.0


@pytest.mark.parametrize("name", ["nominal"] + ROBUST)
def test_funnels_bind_rather_than_sit_far_outside(runs, name):
    _, m = runs(name)
    assert m["funnel_u_closest"] >= 0.5
    assert m["funnel_z_closest"] >= 0.3
    assert m["F_z_at_30s"] <= 2.0


def test_depth_profile_is_tracked(runs):
    data, m = runs("depth-profile")
    t, z = data["time"], data["plant.z"]
    assert m["z_track_max"] <= 0.08
    assert m["funnel_breaches"] == 0
    assert abs(z[-1] - 10.0) <= 0.01
    assert abs(np.interp(75.0, t, z) - 20.0) <= 0.01, "holds 20 m"


def test_paper_output_without_lookahead_diverges(runs):
    data, m = runs("paper-no-lookahead")
    theta = np.abs(data["plant.theta"])
    t_bad = data["time"][np.argmax(theta > 60 * DEG)]
    assert theta.max() > 60 * DEG and t_bad < 5.0
    assert m["funnel_breaches"] > 0


def test_paper_reaching_law_leaves_the_funnel_more_than_the_robust_one(runs, plant_fmu):
    """Both against the same tight depth funnel (0.07/0.03/0.1), with the
    speed loop of the sampled sensors (SLOW_SPEED), every parameter x0.8:
    the printed law breaches twice and ends 1.6 cm off; the robust one
    touches the funnel once (this draw sat at 0.992 of it before the speed
    law's disturbance filter, docs/controller.md §8) and ends within 4 mm."""
    from auvsim.metrics import closed_loop_metrics
    from auvsim.scenarios import SLOW_SPEED, TIGHT_DEPTH_FUNNEL, _closed_loop, scaled_plant
    _, paper = runs("paper-reaching-law")
    robust = closed_loop_metrics(_closed_loop(scaled_plant(0.8, "all"),
                                              {**TIGHT_DEPTH_FUNNEL, **SLOW_SPEED},
                                              disturbed=True)(plant_fmu.parent).run(90.0, 0.01))
    assert paper["funnel_breaches"] >= 2 and robust["funnel_breaches"] < paper["funnel_breaches"]
    assert paper["z_last_error"] > 3.0 * robust["z_last_error"]


def test_jacobi_coupling_adds_a_step_of_delay_but_keeps_the_metrics(runs):
    _, gs = runs("nominal")
    _, jac = runs("nominal", coupling="jacobi")
    assert jac["u_settle_2pct"] <= 6.0 and jac["z_settle_2pct"] <= 45.0
    assert jac["z_overshoot"] <= 0.02 and jac["funnel_breaches"] == 0
    assert abs(jac["z_settle_2pct"] - gs["z_settle_2pct"]) < 1.0
