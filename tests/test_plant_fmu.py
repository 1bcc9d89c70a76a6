"""AuvPlant.fmu through fmpy 0.3.32: validation, simulate_fmu, accuracy
against the independent SciPy reference, trim, variable steps, misuse."""

import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from auvsim import reference as ref

STATES = list(ref.STATE_NAMES)
INPUTS = ["F_P", "delta", "Z_H", "M_P"]
FMI_ERROR, FMI_DISCARD = 3, 2


def test_validate_fmu_reports_nothing(plant_fmu):
    assert validate_fmu(str(plant_fmu)) == []


def test_model_description_carries_table1_units_and_structure(plant_fmu):
    md = read_model_description(str(plant_fmu))
    v = {x.name: x for x in md.modelVariables}
    for name, value in {**ref.TABLE1, **ref.EXTRA_DEFAULTS}.items():
        assert v[name].causality == "parameter", name
        assert float(v[name].start) == value, name
    assert [v[n].causality for n in INPUTS] == ["input"] * 4
    assert [v[n].causality for n in STATES] == ["output"] * 6
    units = {n: v[n].unit for n in INPUTS + STATES}
    assert units == {"F_P": "N", "delta": "rad", "Z_H": "N", "M_P": "N.m", "u": "m/s",
                     "w": "m/s", "q": "rad/s", "theta": "rad", "z": "m", "x": "m"}
    assert v["delta"].displayUnit == "deg"
    assert float(v["u0"].start) == 1.0
    assert all(o.dependencies == [] for o in md.outputs), "no direct feedthrough"
    initial = {u.variable.name: [d.name for d in u.dependencies] for u in md.initialUnknowns}
    assert initial == {s: [s + "0"] for s in STATES}
    cs = md.coSimulation
    assert cs.canHandleVariableCommunicationStepSize and cs.modelIdentifier == "AuvPlant"
    de = md.defaultExperiment
    assert (float(de.stopTime), float(de.stepSize)) == (90.0, 0.01)
    assert md.guid.startswith("{") and len(md.guid) == 38


def test_simulate_fmu_default_experiment_matches_reference(plant_fmu):
    result = simulate_fmu(str(plant_fmu))
    t = result["time"]
    # fmpy doubles the DefaultExperiment step (0.01 s) until <= 1000 output points
    assert t[-1] == pytest.approx(90.0) and (t[1] - t[0]) / 0.01 == pytest.approx(16.0)
    got = np.column_stack([result[s] for s in STATES])
    assert np.isfinite(got).all()
    # Inputs are constant (0), so one continuous integration is the ZOH reference.
    p = ref.params()
    sol = ref.solve_ivp(lambda _t, y: ref.derivatives(y, 0.0, 0.0, 0.0, 0.0, p), (0.0, 90.0),
                        [1, 0, 0, 0, 0, 0], method="DOP853", rtol=1e-10, atol=1e-12, t_eval=t)
    err = ref.relative_error(got, sol.y.T)
    print("default experiment relative error per state", dict(zip(STATES, err)))
    assert (err < 1e-6).all(), err


def _inputs(times):
    return np.column_stack([
        5.0 + 0 * times,
        0.1 * np.sin(0.5 * times),
        0.3 * np.sin(times),
        0.2 * np.cos(1.5 * times),
    ])


def _run_open_loop(fmu_path, times, u_table, start_values=None):
    signals = np.zeros(len(times), dtype=[("time", float)] + [(n, float) for n in INPUTS])
    signals["time"] = times
    for k, n in enumerate(INPUTS):
        signals[n] = u_table[:, k]
    h = times[1] - times[0]
    result = simulate_fmu(str(fmu_path), stop_time=times[-1], output_interval=h,
                          input=signals, start_values=start_values or {}, output=STATES)
    return np.column_stack([result[s] for s in STATES])


@pytest.mark.parametrize("case", ["nominal", "perturbed"])
def test_open_loop_matches_independent_reference(plant_fmu, case):
    times = np.linspace(0.0, 20.0, 2001)
    u_table = _inputs(times)
    if case == "nominal":
        start, p, x0 = {}, ref.params(), [1, 0, 0, 0, 0, 0]
    else:
        changes = {k: 1.2 * v for k, v in ref.TABLE1.items() if k[0] in "XZM"}
        changes["X_uabsu"] = -1.62
        start = dict(changes, u0=1.5, theta0=0.2, q0=-0.05, z0=3.0)
        p, x0 = ref.params(**changes), [1.5, 0, -0.05, 0.2, 3.0, 0]
    got = _run_open_loop(plant_fmu, times, u_table, start)
    want = ref.simulate_zoh(x0, times, u_table, p)
    err = ref.relative_error(got, want)
    print(f"{case}: relative error per state", dict(zip(STATES, err)))
    assert (err < 1e-6).all(), err


def test_independent_trim_and_trim_hold_for_two_seconds(plant_host):
    p = ref.params()
    w, th, d, fp = ref.level_trim(2.0, p)
    # the independent numbers quoted in docs/plant-model.md
    assert w == pytest.approx(-0.063426, abs=5e-7)
    assert math.degrees(th) == pytest.approx(-1.81641, abs=5e-6)
    assert math.degrees(d) == pytest.approx(-6.61822, abs=5e-6)
    assert fp == pytest.approx(0.032719, abs=5e-7)

    vr = plant_host.vr
    fmu = plant_host.slave("trim")
    fmu.setReal([vr["u0"], vr["w0"], vr["theta0"], vr["z0"]], [2.0, w, th, 20.0])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.setReal([vr["F_P"], vr["delta"]], [fp, d])
    worst = np.zeros(6)
    trim = np.array([2.0, w, 0.0, th, 20.0])
    for k in range(200):
        fmu.doStep(k * 0.01, 0.01)
        x = np.array(fmu.getReal([vr[s] for s in STATES]))
        worst = np.maximum(worst[:5], np.abs(x[:5] - trim))
    print("largest deviation from trim over 2 s", dict(zip(STATES, worst)))
    assert (worst < 1e-7).all(), worst
    fmu.terminate()
    fmu.freeInstance()


def test_variable_steps_give_the_fixed_step_result(plant_host):
    vr = plant_host.vr
    out = [vr[s] for s in STATES]

    def run(steps):
        fmu = plant_host.slave("steps")
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.setReal([vr["F_P"], vr["delta"]], [5.0, 0.05])
        t, samples = 0.0, {}
        for h in steps:
            fmu.doStep(t, h)
            t += h
            samples[round(t, 9)] = np.array(fmu.getReal(out))
        fmu.terminate()
        fmu.freeInstance()
        return samples

    fixed = run([0.01] * 500)
    varied = run([[0.004, 0.016, 0.01, 0.0025, 0.0175][k % 5] for k in range(500)])
    common = sorted(set(fixed) & set(varied))
    assert len(common) >= 100
    diff = max(np.abs(fixed[t] - varied[t]).max() for t in common)
    print("largest difference fixed vs variable steps", diff)
    assert diff < 1e-8


def test_one_10ms_step_from_closed_loop_states_is_accurate_to_1e_8(plant_host):
    """The accuracy bound of docs/performance.md for the timed doStep: one 10 ms step from
    60 states and commands of the disturbed closed loop (the NumPy loop,
    sampled every 1.5 s), each from its own initialisation, against DOP853
    at rtol 1e-12 with the same held inputs. Error per state as in
    docs/plant-model.md: max |FMU - reference| over the samples divided by
    the largest |reference| value of that state (at least 1e-3)."""
    from auvsim.numpy_loop import simulate
    loop = simulate(90.0, 0.01, disturbed=True)
    vr = plant_host.vr
    p = ref.params()
    fmu = plant_host.slave("accuracy")
    got, want = [], []
    for k in range(0, 9000, 150):
        x0 = [float(loop[s][k]) for s in STATES]
        inputs = [float(loop[n][k]) for n in INPUTS]
        fmu.reset()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr[s + "0"] for s in STATES], x0)
        fmu.exitInitializationMode()
        fmu.setReal([vr[n] for n in INPUTS], inputs)
        fmu.doStep(0.0, 0.01)
        got.append(fmu.getReal([vr[s] for s in STATES]))
        sol = ref.solve_ivp(lambda _t, y, inputs=inputs: ref.derivatives(y, *inputs, p),
                            (0.0, 0.01), x0,
                            method="DOP853", rtol=1e-12, atol=1e-14)
        want.append(sol.y[:, -1])
    fmu.terminate()
    fmu.freeInstance()
    err = ref.relative_error(np.array(got), np.array(want))
    print("one 10 ms doStep, relative error per state", dict(zip(STATES, err)))
    assert (err <= 1e-8).all(), err


def _initialised(host, name="bad"):
    fmu = host.slave(name)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    return fmu


def test_wrong_guid_is_refused_with_a_message(plant_host):
    with pytest.raises(Exception, match="Failed to instantiate"):
        plant_host.slave("guid", guid="{00000000-0000-0000-0000-000000000000}")
    assert plant_host.messages.has(FMI_ERROR, "fmi2Instantiate", "fmuGUID",
                                   "{00000000-0000-0000-0000-000000000000}", plant_host.md.guid)


def test_unknown_value_reference_is_an_error(plant_host):
    fmu = _initialised(plant_host)
    with pytest.raises(FMICallException):
        fmu.getReal([9999])
    assert plant_host.messages.has(FMI_ERROR, "fmi2GetReal", "unknown Real value reference 9999")


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_input_is_an_error(plant_host, value):
    fmu = _initialised(plant_host)
    with pytest.raises(FMICallException):
        fmu.setReal([plant_host.vr["F_P"]], [value])
    assert plant_host.messages.has(FMI_ERROR, "fmi2SetReal", "'F_P'", "not finite")


@pytest.mark.parametrize("h", [0.0, -1.0, math.nan])
def test_non_positive_step_is_an_error(plant_host, h):
    fmu = _initialised(plant_host)
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, h)
    assert plant_host.messages.has(FMI_ERROR, "fmi2DoStep", "communicationStepSize",
                                   "must be finite and > 0")


def test_calls_in_the_wrong_state_are_errors(plant_host):
    fmu = plant_host.slave("state")
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, 0.01)
    assert plant_host.messages.has(FMI_ERROR, "fmi2DoStep: illegal call sequence",
                                   "state Instantiated")
    fmu2 = _initialised(plant_host, "state2")
    fmu2.terminate()
    with pytest.raises(FMICallException):
        fmu2.terminate()
    assert plant_host.messages.has(FMI_ERROR, "fmi2Terminate: illegal call sequence",
                                   "state Terminated")


def test_runaway_is_discarded_without_nan_outputs(plant_host):
    vr = plant_host.vr
    fmu = _initialised(plant_host, "runaway")
    fmu.setReal([vr["F_P"]], [1e9])
    with pytest.raises(FMICallException) as failure:
        fmu.doStep(0.0, 1.0)
    assert failure.value.status == FMI_DISCARD
    assert plant_host.messages.has(FMI_DISCARD, "fmi2DoStep", "discarded")
    values = fmu.getReal([vr[s] for s in STATES])
    assert values == [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
