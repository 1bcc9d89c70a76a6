"""Model-level faults through the packaged FMUs in fmpy (docs/controller.md
section 9.1): a NaN measurement is refused at fmi2SetReal; a sensor dropout
signalled with u_valid / z_valid is bridged by the observer's prediction,
whatever value the dead sensor sends; reference steps re-arm the funnels
without a breach; below the depth-control threshold the fin stays at zero.
Every command stays finite and within the actuator limits. The library-level
versions of these runs (no FMI) are in crates/auv-control/tests/closed_loop.rs."""

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from auvsim.master import CoSimulation, Fmu
from auvsim.scenarios import (CONTROLLER_OUTPUTS, LOOP, PAPER_SENSORS, PLANT_STATES,
                              paper_disturbances)
from fmi_host import Host

STEP = 0.01


def closed_loop(plant_fmu, controller_fmu, stop, controller_signals, plant_start=None,
                controller_start=None):
    fmus = {"controller": Fmu(controller_fmu, "faults-controller"),
            "plant": Fmu(plant_fmu, "faults-plant")}
    sim = CoSimulation(fmus, LOOP, ["controller", "plant"])
    signals = {"controller": {"u_ref": lambda t: 2.0, "z_ref": lambda t: 20.0,
                              **controller_signals},
               "plant": paper_disturbances()}
    try:
        return sim.run(stop, STEP, start_values={"plant": plant_start or {},
                                                 "controller": {**PAPER_SENSORS,
                                                                **(controller_start or {})}},
                       signals=signals,
                       record={"plant": PLANT_STATES,
                               "controller": CONTROLLER_OUTPUTS + ["z"]})
    finally:
        sim.close()


def commands_sane(data):
    for name in ("controller.F_P", "controller.delta", "controller.w_hat",
                 "controller.q_hat", "controller.theta_hat", "controller.e_z"):
        assert np.isfinite(data[name]).all(), name
    assert np.abs(data["controller.delta"]).max() <= math.radians(25.0) + 1e-12
    assert data["controller.F_P"].min() >= -30.0 and data["controller.F_P"].max() <= 60.0


def window(data, name, t0, t1):
    t = data["time"]
    return data[name][(t >= t0 - 1e-9) & (t < t1 - 1e-9)]


def test_nan_measurement_is_refused_and_names_the_variable(controller_fmu):
    host = Host(controller_fmu)
    try:
        fmu = host.slave("nan-z", logging_on=True)
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.doStep(0.0, STEP)
        with pytest.raises(Exception, match="fmi2Error|status 3"):
            fmu.setReal([host.vr["z"]], [math.nan])
        assert host.messages.has(3, "fmi2SetReal", "'z'", "NaN", "not finite", "nothing stored")
        # Nothing was stored; after fmi2Reset the instance runs again.
        fmu.reset()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.doStep(0.0, STEP)
        assert math.isfinite(fmu.getReal([host.vr["delta"]])[0])
        fmu.terminate()
        fmu.freeInstance()
    finally:
        host.close()


def test_dropout_at_initialization_is_an_error(controller_fmu):
    host = Host(controller_fmu)
    try:
        fmu = host.slave("dropout-at-start", logging_on=True)
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setBoolean([host.vr["z_valid"]], [False])
        with pytest.raises(FMICallException, match=r"status 3 \(error\)"):
            fmu.exitInitializationMode()
        assert host.messages.has(3, "fmi2ExitInitializationMode", "z_valid = false")
        fmu.freeInstance()
    finally:
        host.close()


def test_dead_sensor_value_is_ignored_during_a_dropout(controller_fmu):
    """Two controllers get the same measurements, except that during a 1 s
    dropout (z_valid = false) one of them reads 1000 m from the dead sensor:
    their outputs are bit-identical at every step."""
    host = Host(controller_fmu)
    try:
        a, b = host.slave("dropout-a"), host.slave("dropout-b")
        for fmu in (a, b):
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
        vr = host.vr
        outs = [vr[n] for n in ("F_P", "delta", "w_hat", "q_hat", "theta_hat", "z_dot_hat",
                                "e_z", "funnel_z")]
        dropouts = 0
        for k in range(3000):
            t = k * STEP
            dead = 10.0 <= t < 11.0
            z = 0.5 * t if t < 40 else 20.0
            for fmu, z_seen in ((a, z), (b, 1000.0 if dead else z)):
                fmu.setReal([vr["u"], vr["z"]], [1.0 + 0.025 * min(t, 40.0), z_seen])
                fmu.setBoolean([vr["z_valid"]], [not dead])
                fmu.doStep(t, STEP)
            ya, yb = a.getReal(outs), b.getReal(outs)
            assert np.array_equal(np.array(ya).view(np.uint64), np.array(yb).view(np.uint64)), t
            assert np.isfinite(ya).all()
            dropouts += dead
        assert dropouts == 100
        for fmu in (a, b):
            fmu.terminate()
            fmu.freeInstance()
    finally:
        host.close()


def test_short_depth_dropout_is_bridged(plant_fmu, controller_fmu):
    """z_valid = false for 1 s at t = 50 s in the closed loop."""
    data = closed_loop(plant_fmu, controller_fmu, 70.0,
                       {"z_valid": lambda t: not 50.0 <= t < 51.0})
    reference = closed_loop(plant_fmu, controller_fmu, 70.0, {})
    commands_sane(data)
    dev = np.abs(window(data, "plant.z", 50.0, 60.0) - 20.0).max()
    diff = np.abs(data["plant.z"] - reference["plant.z"]).max()
    print(f"1 s depth dropout: max |z - 20| over 50-60 s {dev:.4f} m, max |z - z_nominal| "
          f"{diff:.4f} m, breaches {int(data['controller.funnel_breaches'][-1])}")
    assert dev <= 0.05 and diff <= 0.05
    assert data["controller.funnel_breaches"][-1] == 0


def test_long_depth_dropout_drifts_and_recovers(plant_fmu, controller_fmu):
    """10 s without depth: the estimator's prediction drifts by decimetres
    (unstable pitch mode, unmeasured M_P; 3 s drift by about 2 cm); on
    return the funnel re-arms and the loop recovers."""
    data = closed_loop(plant_fmu, controller_fmu, 95.0,
                       {"z_valid": lambda t: not 50.0 <= t < 60.0})
    commands_sane(data)
    dev = np.abs(window(data, "plant.z", 50.0, 65.0) - 20.0).max()
    last = np.abs(window(data, "plant.z", 90.0, 95.0) - 20.0).max()
    print(f"10 s depth dropout: max |z - 20| {dev:.3f} m, last 5 s {last:.4f} m, breaches "
          f"{int(data['controller.funnel_breaches'][-1])}")
    assert 0.05 < dev <= 1.0 and last <= 0.05


def test_reference_steps_rearm_without_breach(plant_fmu, controller_fmu):
    data = closed_loop(plant_fmu, controller_fmu, 120.0, {
        "u_ref": lambda t: 2.0 if t < 40.0 else 1.5,
        "z_ref": lambda t: 20.0 if t < 60.0 else 30.0,
    })
    commands_sane(data)
    u_end = np.abs(window(data, "plant.u", 50.0, 60.0) - 1.5).max()
    z_end = np.abs(window(data, "plant.z", 110.0, 120.0) - 30.0).max()
    overshoot = max(0.0, (data["plant.z"] - 30.0).max())
    print(f"reference steps: |u - 1.5| {u_end:.2e} m/s, |z - 30| {z_end:.4f} m, "
          f"overshoot {overshoot:.4f} m")
    assert u_end <= 0.02 and z_end <= 0.05 and overshoot <= 0.05
    assert data["controller.funnel_breaches"][-1] == 0


def test_below_the_depth_threshold_the_fin_stays_at_zero(plant_fmu, controller_fmu):
    data = closed_loop(plant_fmu, controller_fmu, 20.0, {"u_ref": lambda t: 0.3},
                       plant_start={"u0": 0.3})
    commands_sane(data)
    assert (data["controller.delta"] == 0.0).all()
    assert (data["plant.u"] < 0.5).all()


def _recovery_run(controller_fmu, name, setup, during, steps=300, u0=1.0):
    """The controller alone through fmpy with a recording logger: `setup`
    Real parameters, `during(fmu, k)` before step k; returns the host's
    messages, the `recoveries` output and the commands of every step."""
    host = Host(controller_fmu)
    try:
        fmu = host.slave(name, logging_on=True)
        fmu.setupExperiment(startTime=0.0)
        for k, v in setup.items():
            fmu.setReal([host.vr[k]], [v])
        fmu.setReal([host.vr["u"]], [u0])
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        commands = []
        for k in range(steps):
            during(fmu, host.vr, k)
            fmu.doStep(k * STEP, STEP)
            commands.append(fmu.getReal([host.vr["F_P"], host.vr["delta"]]))
        recoveries = fmu.getInteger([host.vr["recoveries"]])[0]
        fmu.terminate()
        fmu.freeInstance()
        return host.messages, recoveries, np.array(commands)
    finally:
        host.close()


WARNING, OK = 1, 0


def test_a_model_without_trim_is_a_warning_and_counted(controller_fmu):
    """An internal model with no level-flight trim (W = 3000 N against
    B = 306 N): the estimator is designed at rest instead, which the user is
    told (docs/robustness.md: this fallback used to be silent)."""
    messages, recoveries, commands = _recovery_run(
        controller_fmu, "no-trim", {"W": 3000.0}, lambda f, vr, k: None)
    assert messages.has(WARNING, "fmi2DoStep", "no level-flight trim", "u = 2 m/s")
    assert all(m[3] == "logStatusWarning" for m in messages if m[1] == WARNING)
    assert recoveries == 1
    assert np.isfinite(commands).all()


@pytest.mark.parametrize("signal, value, fragments", [
    ("z", 1e300, ["estimate was not finite after the measurement update",
                  "fin command was not finite; delta = 0 commanded"]),
    ("u", 1e300, ["estimate was not finite", "thrust command was not finite; F_P = 0"]),
])
def test_an_absurd_sample_is_recovered_from_with_warnings(controller_fmu, signal, value,
                                                          fragments):
    """One absurd (finite) sample at step 100: the estimate and the command
    it spoils are replaced, each with an fmi2Warning naming what happened,
    counted in `recoveries`; within 0.2 s the controller commands finite
    values again and warns no more (before the bad-input work of docs/robustness.md the fin stayed at a
    silent 0 for the rest of the run)."""
    normal = {"z": 0.0, "u": 1.0}[signal]
    messages, recoveries, commands = _recovery_run(
        controller_fmu, f"absurd-{signal}", {},
        lambda f, vr, k: f.setReal([vr[signal]], [value if k == 100 else normal]))
    for fragment in fragments:
        assert messages.has(WARNING, "fmi2DoStep", fragment), fragment
    warned = [m for m in messages if m[1] == WARNING]
    assert recoveries == len(warned) > 0
    assert np.isfinite(commands).all()
    assert max(float(m[2].split("t = ")[1].split(":")[0]) for m in warned) <= 1.2
    assert not any("t = 2" in m[2] for m in warned)


def test_depth_engaging_is_logged_as_an_event_not_a_warning(controller_fmu):
    messages, recoveries, _ = _recovery_run(
        controller_fmu, "engage", {},
        lambda f, vr, k: f.setReal([vr["u"]], [0.2 if k < 50 else 1.0]), steps=100, u0=0.2)
    assert messages.has(OK, "fmi2DoStep", "depth control engaged")
    assert not [m for m in messages if m[1] == WARNING]
    assert recoveries == 0
