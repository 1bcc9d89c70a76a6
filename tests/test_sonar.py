"""AuvSonar through fmpy (docs/guidance.md): the measured ranges against the
closed-form geometry over a flat seabed, the noise and dropouts of the
default sonar, the no-echo conventions, a seabed from a CSV file in the
FMU's resources/ against the equivalent built-in profile, and a malformed
file as an fmi2Error naming the file and the line."""

import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException

from conftest import _fmu
from fmi_host import Host

STEP = 0.01


@pytest.fixture(scope="session")
def sonar_fmu():
    return _fmu("AuvSonar")


def pose_input(stop, z=lambda t: 15.0 + 0.1 * t, theta=lambda t: 0.0, u=2.0):
    t = np.arange(0.0, stop + STEP / 2, STEP)
    rows = [(ti, u * ti, z(ti), theta(ti)) for ti in t]
    return np.array(rows, dtype=[("time", float), ("x", float), ("z", float),
                                 ("theta", float)])


def run(sonar_fmu, stop=60.0, start_values=None, **pose):
    return simulate_fmu(str(sonar_fmu), stop_time=stop, step_size=STEP, output_interval=STEP,
                        input=pose_input(stop, **pose), start_values=start_values or {},
                        output=["range_down", "valid_down", "range_forward", "valid_forward",
                                "altitude_true"])


def test_ideal_sonar_is_the_geometry(sonar_fmu):
    """Level flight over a flat seabed at 25 m: the down beam reads the
    altitude, the 45 deg beam altitude / cos(45 - 3 deg); pitched nose up by
    theta the down beam reads altitude / cos(theta - 3 deg) (theta > 3 deg).
    The pose set before fmi2DoStep(t, h) is the pose the step ends at, so
    the outputs at t_k are those of the input at t_(k-1) (as AuvDepthSensor)."""
    r = run(sonar_fmu, 20.0, {"ideal": True})
    h = 25.0 - (15.0 + 0.1 * r["time"][:-1])
    assert np.allclose(r["altitude_true"][1:], h, atol=1e-12)
    assert np.allclose(r["range_down"][1:], h, atol=1e-12)
    assert np.allclose(r["range_forward"][1:], h / math.cos(math.radians(42.0)), atol=1e-12)
    th = math.radians(8.0)
    r = run(sonar_fmu, 5.0, {"ideal": True}, theta=lambda t: th)
    h = 25.0 - (15.0 + 0.1 * r["time"][:-1])
    assert np.allclose(r["range_down"][1:], h / math.cos(th - math.radians(3.0)), atol=1e-12)


def test_default_sonar_noise_rate_and_dropouts(sonar_fmu):
    """The default sonar over 10 minutes: pings at 10 Hz held between them,
    errors against the truth 50 ms earlier with the stated standard
    deviation (2 cm + 0.2 % of range, quantised to 2 cm), about 1 % of the
    pings without an echo, reported as range 0."""
    stop = 600.0
    r = run(sonar_fmu, stop, z=lambda t: 20.0)
    valid = r["valid_down"].astype(bool)
    assert (r["range_down"][~valid] == 0.0).all()
    pings = r[::10]  # the samples at the ping instants (t = k / 10 s)
    v = pings["valid_down"].astype(bool)
    drop = 1.0 - v.mean()
    assert 0.005 < drop < 0.016, drop
    e = pings["range_down"][v] - 5.0
    sd = e.std()
    want = math.sqrt((0.02 + 0.002 * 5.0) ** 2 + 0.02 ** 2 / 12.0)  # noise + quantisation
    assert abs(sd - want) < 0.08 * want, (sd, want)
    assert abs(e.mean()) < 4 * want / math.sqrt(v.sum())
    assert np.allclose(np.round(pings["range_down"][v] / 0.02) * 0.02, pings["range_down"][v])


def test_no_echo_conventions(sonar_fmu):
    """Above the maximum range (60 m over a 25 m seabed is impossible; take a
    seabed at 100 m): no echo, range 0 or range_max as set."""
    for no_echo, expected in [(0, 0.0), (1, 50.0)]:
        r = run(sonar_fmu, 2.0, {"seabed_depth": 100.0, "no_echo": no_echo}, z=lambda t: 20.0)
        assert not r["valid_down"].any() and not r["valid_forward"].any()
        assert (r["range_down"] == expected).all() and (r["range_forward"] == expected).all()
        assert (r["altitude_true"][1:] == 80.0).all()


@pytest.mark.parametrize("file, built_in", [
    ("ramp10.csv", {"seabed_profile": 1, "seabed_x0": 50.0, "seabed_length": 60.0}),
    ("seamount.csv", {"seabed_profile": 4, "seabed_x0": 100.0, "seabed_length": 60.0,
                      "seabed_height": 8.0}),
    ("step3.csv", {"seabed_profile": 3, "seabed_x0": 80.0, "seabed_height": 3.0}),
])
def test_a_seabed_file_gives_the_run_of_its_built_in_profile(sonar_fmu, file, built_in):
    """The shipped CSV files (in the archive's resources/, found through the
    resource location fmpy passes) against the built-in profiles they
    describe: the same valid flags and the same ranges within 1e-9 m (a
    polyline cut at other points rounds differently)."""
    a = run(sonar_fmu, 80.0, built_in)
    b = run(sonar_fmu, 80.0, {"seabed_profile": 5, "seabed_file": file})
    for name in ["valid_down", "valid_forward"]:
        assert (a[name] == b[name]).all(), name
    for name in ["range_down", "range_forward", "altitude_true"]:
        assert np.abs(a[name] - b[name]).max() < 1e-9, name
    # and the profile is really there: the altitude changes over the run
    assert np.ptp(a["altitude_true"]) > 2.0


def test_a_malformed_seabed_file_is_an_error_naming_file_and_line(sonar_fmu, tmp_path):
    bad = tmp_path / "seabed.csv"
    bad.write_text("x, depth\n0, 25\n10, 24\n10, 23\n10, 22\n")
    host = Host(sonar_fmu)
    try:
        fmu = host.slave("bad-file", logging_on=True)
        fmu.setupExperiment(startTime=0.0)
        fmu.setInteger([host.vr["seabed_profile"]], [5])
        fmu.setString([host.vr["seabed_file"]], [str(bad)])
        fmu.enterInitializationMode()
        with pytest.raises(FMICallException, match=r"status 3 \(error\)"):
            fmu.exitInitializationMode()
        assert host.messages.has(3, "fmi2ExitInitializationMode",
                                 f"seabed file '{bad}', line 5", "a third time"), host.messages
        fmu.freeInstance()
    finally:
        host.close()
