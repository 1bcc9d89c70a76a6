"""The six-FMU bottom follower of docs/guidance.md through the project's fmpy
master: AuvSonar -> AuvGuidance -> AuvController -> AuvThruster -> AuvPlant
-> (AuvDepthSensor, AuvSonar), the paper's disturbances, the realistic
sensor and thruster, the default sonar, u_ref = 2 m/s, altitude_ref = 5 m.
Each test states a point of the issue's "done when" and checks it on the
scenario of that name (`python -m auvsim run <name>` shows it)."""

import functools

import numpy as np
import pytest

from auvsim.metrics import bottom_metrics
from auvsim.scenarios import SCENARIOS


@functools.lru_cache(maxsize=None)
def _run(name, dist):
    return SCENARIOS[name].run(dist)


@pytest.fixture(scope="module")
def run(plant_fmu):
    dist = plant_fmu.parent
    for f in ("AuvSonar.fmu", "AuvGuidance.fmu"):
        assert (dist / f).exists(), f"{f} missing: cargo xtask package"
    return lambda name: _run(name, dist)


def metrics(run, name):
    sc = SCENARIOS[name]
    return bottom_metrics(run(name), window_x=sc.window_x, window_t=sc.window_t)


def test_flat_seabed_settles_and_holds_the_altitude(run):
    """Flat seabed at 25 m: within 10 cm of 5 m by 45 s, max |altitude - 5|
    over the last 10 s <= 5 cm, no funnel breach; with the AHRS-using
    controller too."""
    m = metrics(run, "bottom-flat")
    assert m["settle_10cm"] <= 45.0 and m["breaches"] == 0, m
    assert m["alt_err_last"] <= 0.05, m
    a = metrics(run, "bottom-flat-ahrs")
    assert a["settle_10cm"] <= 45.0 and a["alt_err_last"] <= 0.05, a


def test_flat_seabed_bound_holds_on_every_seed(plant_fmu):
    """The flat-seabed bound is not one lucky noise sequence: with the depth
    sensor's and the sonar's seeds 1-10 (the same seed for both) the
    depth-only default keeps max |altitude - 5| over the last 10 s <= 5 cm
    in every run, within 10 cm by 45 s and with no breach."""
    sc = SCENARIOS["bottom-flat"]
    worst = []
    for seed in range(1, 11):
        system = sc.build(plant_fmu.parent)
        system.start_values["sonar"]["seed"] = seed
        system.start_values["sensor"]["seed"] = seed
        m = bottom_metrics(system.run(sc.stop_time, sc.step))
        assert m["settle_10cm"] <= 45.0 and m["breaches"] == 0, (seed, m)
        worst.append(m["alt_err_last"])
    assert max(worst) <= 0.05, worst


@pytest.mark.parametrize("name", ["bottom-ramp-up", "bottom-ramp-down"])
def test_slopes_are_followed(run, name):
    """10 deg ramps: after the first 10 s on the slope, |altitude error| <=
    0.3 m and RMS <= 0.15 m."""
    m = metrics(run, name)
    assert m["win_max"] <= 0.3 and m["win_rms"] <= 0.15, m


@pytest.mark.parametrize("name", ["bottom-seamount", "bottom-step"])
def test_obstacles_never_bring_the_vehicle_closer_than_altitude_min(run, name):
    """The seamount (8 m over 60 m) and the 3 m step: the true altitude
    never drops below altitude_min = 2 m (with the forward beam; without it
    the closest approaches are reported in docs/guidance.md)."""
    m = metrics(run, name)
    assert m["alt_min"] >= 2.0, m
    without = metrics(run, f"{name}-no-preview")
    assert without["alt_min"] < m["alt_min"], (without, m)


def test_a_short_echo_loss_holds_and_a_long_one_climbs(run):
    """A 5 s echo loss over the flat seabed: the altitude stays within
    0.5 m (the guidance holds, mode 1); a 20 s loss (timeout 10 s): the
    vehicle climbs toward depth_safe = 2 m in mode 2."""
    m = metrics(run, "bottom-outage-5s")
    assert m["win_max"] <= 0.5 and m["mode_max"] == 1, m
    d = run("bottom-outage-20s")
    t = d["time"]
    lost = (t > 71.0) & (t < 80.0)
    assert (d["guidance.mode"][lost] == 2).all()
    assert d["plant.z"][np.searchsorted(t, 80.0)] < 15.0, "climbing"
    assert d["guidance.z_ref_dot"][lost].max() < 0.0
    after = t > 95.0
    assert (d["guidance.mode"][after] == 0).all(), "following again"


def test_multipath_spikes_are_rejected(run):
    """5 % multipath spikes: the flat-seabed bound at most doubles."""
    flat = metrics(run, "bottom-flat")
    spikes = metrics(run, "bottom-spikes")
    assert spikes["alt_err_last"] <= 2.0 * flat["alt_err_last"], (spikes, flat)
    assert spikes["mode_max"] <= 1 and spikes["alt_min"] > 4.5


def test_a_seabed_file_gives_the_run_of_the_built_in_profile(run):
    """resources/ramp10.csv in AuvSonar against the built-in ramp it
    describes: the whole six-FMU run is the same."""
    a, b = run("bottom-file"), run("bottom-file-builtin")
    for col in ["plant.z", "plant.theta", "controller.delta", "guidance.z_ref"]:
        assert np.array_equal(a[col], b[col]), col
    assert np.abs(a["sonar.altitude_true"] - b["sonar.altitude_true"]).max() < 1e-9


def test_an_altimeter_without_flags_reporting_its_maximum_range(run):
    """Another altimeter's convention: no valid flags connected (the
    connection table leaves them out) and range_max reported for no echo:
    the guidance knows the missing echo from the range alone, and the run
    is the one with the flags, bit for bit."""
    a, b = run("bottom-outage-5s"), run("bottom-no-echo-max")
    assert b["sonar.range_down"][(b["time"] > 61.0) & (b["time"] < 64.0)].min() == 50.0
    for col in ["plant.z", "guidance.z_ref", "guidance.mode"]:
        assert np.array_equal(a[col], b[col]), col


def test_a_third_party_altimeter_with_its_own_names(plant_fmu, exported):
    """EchoSounder, a PythonFMU altimeter with other names (``altitude_m``,
    ``pos_down``, ...), one beam, no valid flag and 0 for no echo, mapped
    onto AuvGuidance by a connection table (ALTIMETER_CONNECTIONS) in
    AuvSonar's place, over a 10 deg ramp: the guidance estimates the slope
    from the single beam along the path and follows it (AuvSonar, ideal
    and unconnected, gives the true altitude)."""
    sc = SCENARIOS["bottom-third-party-altimeter"]
    system = sc.build(plant_fmu.parent)
    system.fmus["altimeter"] = exported / "thirdparty" / "EchoSounder.fmu"
    d = system.run(sc.stop_time, sc.step)
    m = bottom_metrics(d, window_x=sc.window_x)
    assert m["alt_min"] >= 3.5 and m["mode_max"] <= 1, m
    assert m["win_max"] <= 0.2 and m["win_rms"] <= 0.1, m
    assert abs(np.degrees(d["guidance.seabed_slope_hat"][-1]) - 10.0) < 1.0
    # The hull-fixed beam looks 13 m behind in the dive from 25 m: the
    # estimate stays within 1 m of the seabed under the vehicle throughout.
    assert m["estimate_err_max"] <= 1.0, m


@pytest.mark.parametrize("name", ["bottom-single-beam-max-range", "bottom-dvl"])
def test_other_altimeters_follow_the_seamount(run, name):
    """A single downward beam with no valid flag and range_max for no echo
    (a 5 s outage included), and a DVL's fore and aft Janus beams (30 deg)
    as the altitude source: over the 8 m seamount the vehicle never comes
    closer than altitude_min = 2 m, holds through the outage, never
    climbs to the safe depth, and settles within 5 cm of 5 m again."""
    m = metrics(run, name)
    assert m["alt_min"] >= 2.0 and m["mode_max"] <= 1 and m["breaches"] == 0, m
    assert m["alt_err_last"] <= 0.05, m
