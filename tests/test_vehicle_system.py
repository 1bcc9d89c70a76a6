"""The four-FMU vehicle (docs/devices.md, docs/controller.md §13): AuvController -> AuvThruster
-> AuvPlant -> AuvDepthSensor -> AuvController through the project's fmpy
master (python/auvsim/scenarios.py, VEHICLE_LOOP). With ideal devices it
must equal the two-FMU loop bit for bit; with the thruster's lag the loop
still settles; the sensor's measurements have the configured statistics and
are reproducible; with the controller's defaults the realistic chain meets
the targets of docs/controller.md §13 depth-only and with the AHRS, for the nominal plant over
sensor seeds 1-10 and under plant-model error over seeds 1-5
(docs/controller.md, docs/devices.md)."""

from pathlib import Path

import numpy as np
import pytest

from auvsim.metrics import closed_loop_metrics
from auvsim.scenarios import SCENARIOS

DIST = Path(__file__).resolve().parent.parent / "dist"


@pytest.fixture(scope="module")
def runs(plant_fmu, controller_fmu):
    for name in ("AuvThruster", "AuvDepthSensor"):
        if not (DIST / f"{name}.fmu").exists():
            pytest.fail(f"dist/{name}.fmu is missing: run `cargo xtask package`")
    names = ["disturbed", "vehicle-ideal", "vehicle-thruster", "vehicle-sensor",
             "vehicle-realistic"]
    return {n: SCENARIOS[n].run(DIST) for n in names}


def test_ideal_devices_reproduce_the_two_fmu_loop_bit_for_bit(runs):
    a, b = runs["disturbed"], runs["vehicle-ideal"]
    columns = [c for c in a.dtype.names if c in b.dtype.names and c != "time"]
    assert len(columns) >= 15
    for c in columns:
        assert np.array_equal(a[c].view(np.uint64), b[c].view(np.uint64)), c


def test_thruster_lag_delays_thrust_and_keeps_the_depth_metrics(runs):
    d = runs["vehicle-thruster"]
    t, demand, thrust, rpm = (d["time"], d["thruster.F_demand"], d["thruster.thrust"],
                              d["thruster.rpm"])
    assert rpm.min() >= -750.0 - 1e-9 and rpm.max() <= 1500.0 + 1e-9
    # At the start the demand jumps to the 60 N limit; the delivered thrust
    # rises with the 0.2 s motor lag.
    k = int(np.argmax(demand > 30.0))
    assert thrust[k] < 0.5 * demand[k]
    # The delivered thrust is the propeller law at the shaft speed (defaults:
    # rho 1025, D 0.14 m, K_T = 0.36 - 0.33 J, wake 0.1), with the plant's u.
    n, u = rpm / 60.0, d["plant.u"]
    law = np.where(n >= 0, 1025 * 0.14**4 * 0.36 * n * n - 1025 * 0.14**3 * 0.33 * 0.9 * u * n,
                   -1025 * 0.14**4 * 0.36 * n * n)
    # thrust at t+h uses u at t (held over the step): compare with the u
    # the thruster was given, one sample earlier.
    law_prev = np.where(n[1:] >= 0, 1025 * 0.14**4 * 0.36 * n[1:]**2
                        - 1025 * 0.14**3 * 0.33 * 0.9 * u[:-1] * n[1:],
                        -1025 * 0.14**4 * 0.36 * n[1:]**2)
    assert np.abs(law_prev - thrust[1:]).max() < 1e-9 * max(1.0, np.abs(thrust).max()), \
        np.abs(law - thrust).max()
    # Around zero demand at 2 m/s the lagging shaft passes through the
    # windmill-braking range 0 < n < b/a (about 700 rpm, down to -4.9 N), so
    # the mean delivered thrust is below the mean demand; the speed loop's
    # drift estimate absorbs it and the speed holds.
    late = t >= 60.0
    assert thrust[late].mean() < demand[late].mean()
    assert np.abs(u[late] - 2.0).max() < 0.02
    m = closed_loop_metrics(d)
    print({k: m[k] for k in ("u_settle_2pct", "z_settle_2pct", "z_last_error",
                             "funnel_breaches", "F_P_chatter_rms")})
    assert m["z_last_error"] <= 0.03 and m["z_settle_2pct"] <= 45.0
    assert m["u_settle_2pct"] <= 6.0


def test_measurements_have_the_configured_statistics(runs):
    d = runs["vehicle-sensor"]
    t = d["time"]
    late = t >= 60.0
    err = d["sensor.z_meas"][late] - d["plant.z"][late]
    # Default depth channel: 1 cm white noise, 1 cm resolution, 50 ms
    # latency at 10 Hz, on a vehicle holding depth: the error is the noise
    # plus quantisation (1 cm / sqrt(12)), and values are on the 1 cm grid.
    assert abs(err.mean()) < 0.005
    # (plus what the vehicle moves in 0.1 s of hold and 50 ms of latency)
    assert 0.008 < err.std() < 0.03
    z = d["sensor.z_meas"][late]
    assert np.allclose(z, np.round(z / 0.01) * 0.01, atol=1e-9)
    # Sample-and-hold at 10 Hz: the measurement changes at most every 0.1 s.
    changes = np.nonzero(np.diff(d["sensor.z_meas"]))[0]
    assert np.diff(t[changes + 1]).min() >= 0.1 - 1e-9


def test_noisy_runs_are_reproducible_and_stay_within_the_limits(runs):
    again = SCENARIOS["vehicle-realistic"].run(DIST)
    d = runs["vehicle-realistic"]
    assert np.array_equal(d["plant.z"], again["plant.z"])
    for name in ("vehicle-sensor", "vehicle-realistic"):
        r = runs[name]
        assert np.isfinite(r["controller.delta"]).all() and np.isfinite(r["controller.F_P"]).all()
        assert np.abs(r["controller.delta"]).max() <= np.radians(25.0) + 1e-12
        m = closed_loop_metrics(r)
        print(name, {k: round(m[k], 4) for k in ("z_last_error", "delta_chatter_rms_deg",
                                                  "delta_std_deg", "funnel_breaches")})
        assert m["z_last_error"] <= 0.06 and m["funnel_breaches"] == 0


def _seeds(seeds, controller_start=None, plant_start=None):
    """The metrics of docs/controller.md §13 of the realistic vehicle over sensor seeds."""
    from auvsim.scenarios import _vehicle
    rows = []
    for seed in seeds:
        d = _vehicle({"sensor": {"seed": seed}}, controller_start, plant_start)(DIST).run(90.0, 0.01)
        rows.append(closed_loop_metrics(d))
    keys = ("z_last_error", "z_rms_60_90", "delta_std_deg", "delta_chatter_rms_deg")
    mean = {k: float(np.mean([r[k] for r in rows])) for k in keys}
    breaches = [r["funnel_breaches"] for r in rows]
    print({k: round(v, 4) for k, v in mean.items()}, "breaches", breaches)
    return mean, breaches


def test_depth_only_meets_issue_11_over_ten_sensor_seeds(plant_fmu):
    """Default AuvThruster and AuvDepthSensor, the paper's disturbances,
    the controller's defaults (which describe that sensor): mean over seeds
    1-10 of max |z - 20| over the last 10 s <= 4 cm, RMS over 60-90 s
    <= 2 cm, fin std after 40 s <= 4 deg, fin increments RMS <= 0.4 deg,
    and no funnel breach on any seed."""
    m, breaches = _seeds(range(1, 11))
    assert m["z_last_error"] <= 0.04 and m["z_rms_60_90"] <= 0.02
    assert m["delta_std_deg"] <= 4.0 and m["delta_chatter_rms_deg"] <= 0.4
    assert breaches == [0] * 10


def test_with_the_ahrs_meets_issue_11_over_ten_sensor_seeds(plant_fmu):
    """The same vehicle with the sensor's AHRS channels (0.1 deg, 0.05 deg/s,
    50 Hz) used by the controller: <= 0.6 cm, RMS <= 0.33 cm, fin std
    <= 0.5 deg, no breach."""
    m, breaches = _seeds(range(1, 11), {"use_attitude_sensor": True})
    assert m["z_last_error"] <= 0.006 and m["z_rms_60_90"] <= 0.0033
    assert m["delta_std_deg"] <= 0.5
    assert breaches == [0] * 10


@pytest.mark.parametrize("which, factor", [("hydro", 0.8), ("hydro", 1.2), ("all", 0.8),
                                           ("all", 1.2)])
def test_plant_model_error_with_realistic_sensors(plant_fmu, which, factor):
    """Plant parameters scaled, the controller's model nominal, seeds 1-5:
    <= 6 cm over the last 10 s depth-only and <= 1 cm with the AHRS (means
    over seeds), no breach."""
    from auvsim.scenarios import scaled_plant
    plant = scaled_plant(factor, which)
    m, breaches = _seeds(range(1, 6), None, plant)
    assert m["z_last_error"] <= 0.06 and breaches == [0] * 5
    m, breaches = _seeds(range(1, 6), {"use_attitude_sensor": True}, plant)
    assert m["z_last_error"] <= 0.01 and breaches == [0] * 5
