"""The four-FMU vehicle (issue #6): AuvController -> AuvThruster
-> AuvPlant -> AuvDepthSensor -> AuvController through the project's fmpy
master (python/auvsim/scenarios.py, VEHICLE_LOOP). With ideal devices it
must equal the two-FMU loop bit for bit; with the thruster's lag the loop
still settles; the sensor's measurements have the configured statistics and
are reproducible; with the controller tuned for measured depth the
realistic chain settles within 10 cm (docs/devices.md)."""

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
    assert m["u_settle_2pct"] <= 3.0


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
                                                  "F_P_chatter_rms", "funnel_breaches")})
        # What holds today with the default controller (docs/devices.md):
        # the depth stays within 30 cm of 20 m over the last 10 s.
        assert m["z_last_error"] <= 0.3


def test_tuning_for_measured_depth_over_ten_noise_seeds(plant_fmu):
    """The realistic chain with MEASURED_TUNING, sensor seeds 1-10: no
    funnel breach, fin chatter below 0.6 deg RMS (2.8 deg untuned), depth
    RMS error over 60-90 s below 6 cm, and the depth within 10 cm of 20 m
    over the last 10 s (the issue's target) for the scenario's seed and for
    at least 9 of the 10 seeds (all 10 measured; 39 of 40 over seeds 1-40,
    docs/devices.md)."""
    from auvsim.scenarios import MEASURED_TUNING, _vehicle
    peaks = []
    for seed in range(1, 11):
        d = _vehicle({"sensor": {"seed": seed}}, MEASURED_TUNING)(DIST).run(90.0, 0.01)
        m = closed_loop_metrics(d)
        t = d["time"]
        e = d["plant.z"][t >= 60.0] - 20.0
        assert m["funnel_breaches"] == 0, seed
        assert m["delta_chatter_rms_deg"] < 0.6, seed
        assert np.sqrt(np.mean(e * e)) < 0.06, seed
        peaks.append(m["z_last_error"])
    print("max |z - 20| over the last 10 s per seed:", [round(p, 3) for p in peaks])
    assert peaks[0] <= 0.10, "the scenario's own seed (1)"
    assert sum(p <= 0.10 for p in peaks) >= 9 and max(peaks) < 0.11
