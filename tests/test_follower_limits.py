"""The limits of any reference follower (docs/guidance.md, The limit;
python/auvsim/follower_limits.py) against independent results: seabeds
whose exact following the bounds allow give zero, a seabed that asks for
more acceleration than allowed gives at most the error of the analytic
feasible sinusoid and of the causal follower, and every trajectory keeps
its bounds (checked on the result itself). Synthetic seabeds along x = 2 t,
no FMU run, except the last test, which checks on a real run that the
seabed under the vehicle is rebuilt exactly from ``plant.z`` and
``sonar.altitude_true``."""

import math

import numpy as np
import pytest

from auvsim import follower_limits as fl
from auvsim import seabed_campaign
from auvsim.metrics import bottom_metrics

SPEED = 2.0
TOL = 1e-6  # the interior-point solver's feasibility and optimality, with margin


def track(depth, t_end=100.0, z0=0.0, dt=fl.DT):
    """The seabed ``depth(x)`` along x = 2 t, the vehicle at rest at ``z0``."""
    t = np.arange(0.0, t_end + dt / 2, dt)
    return fl.make_track(t, depth(SPEED * t), z0)


def assert_bounds(tr, lim, rate_max, accel_max, floor=None):
    """The trajectory starts at rest at z0, integrates its rate (trapezoid),
    keeps |z'| <= rate_max, |z''| <= accel_max over every step, and, if
    given, z <= seabed - floor at every grid point."""
    h = tr.dt
    z, v = lim.z, lim.v
    assert abs(z[0] - tr.z0) <= TOL and abs(v[0]) <= TOL
    assert np.max(np.abs(np.diff(z) - 0.5 * h * (v[1:] + v[:-1]))) <= TOL
    assert np.max(np.abs(v)) <= rate_max + TOL
    assert np.max(np.abs(np.diff(v) / h)) <= accel_max + TOL
    assert np.allclose(lim.a, np.diff(v) / h)
    if floor is not None:
        assert np.max(z - (tr.seabed - floor)) <= TOL


@pytest.mark.parametrize("z0, causal_tol", [(20.0, 1e-12), (0.0, 1e-3)])
def test_flat_seabed_gives_zero_for_both(z0, causal_tol):
    """Starting at the reference depth both are exact from the start; from
    the surface the causal follower's dive has settled by 40 s to within
    its exponential tail."""
    tr = track(lambda x: np.full_like(x, 25.0), z0=z0)
    full = fl.full_preview_limit(tr, 40.0)
    causal = fl.causal_limit(tr, 40.0)
    assert full.rms <= 1e-5, full.rms
    assert causal.rms <= causal_tol, causal.rms
    assert_bounds(tr, full, 0.8, 0.15, fl.ALTITUDE_MIN)
    assert_bounds(tr, causal, 0.8, 0.15)


@pytest.mark.parametrize("slope_deg, depth0", [(5.0, 40.0), (-10.0, 25.0)])
def test_ramp_within_the_rate_bound_gives_zero_after_settling(slope_deg, depth0):
    """A slope rising (5 deg, 0.17 m/s at 2 m/s) or falling (10 deg, 0.35
    m/s) all along: followed exactly once the dive from the surface is
    over (window t >= 70 s)."""
    g = math.tan(math.radians(slope_deg))
    assert SPEED * abs(g) < 0.8
    tr = track(lambda x: depth0 - g * x, t_end=110.0)
    full = fl.full_preview_limit(tr, 70.0)
    causal = fl.causal_limit(tr, 70.0)
    assert full.rms <= 1e-5, full.rms
    assert causal.rms <= 1e-3, causal.rms
    assert_bounds(tr, full, 0.8, 0.15, fl.ALTITUDE_MIN)
    assert_bounds(tr, causal, 0.8, 0.15)


def test_sinusoid_within_the_acceleration_bound_gives_zero_with_full_preview():
    """3 m amplitude, 100 m wavelength: A w^2 = 0.047 m/s^2 < 0.15 and A w
    = 0.38 m/s < 0.8 at 2 m/s, so z = seabed - 5 is feasible."""
    amp, wavelength = 3.0, 100.0
    omega = 2 * math.pi * SPEED / wavelength
    assert amp * omega ** 2 < 0.15 and amp * omega < 0.8
    tr = track(lambda x: 25.0 + amp * np.sin(2 * math.pi * x / wavelength))
    full = fl.full_preview_limit(tr, 40.0)
    assert full.rms <= 1e-5, full.rms
    assert_bounds(tr, full, 0.8, 0.15, fl.ALTITUDE_MIN)
    causal = fl.causal_limit(tr, 40.0)
    assert full.rms <= causal.rms


@pytest.mark.parametrize("accel_max", [0.15, 0.3])
def test_sinusoid_beyond_the_acceleration_bound(accel_max):
    """1.5 m amplitude, 30 m wavelength: A w^2 = 0.26 m/s^2 (> 0.15; 0.3
    allows it, but barely with the dive before it), A w = 0.63 m/s < 0.8.
    The QP keeps every bound and does at least as well as the feasible
    phase-matched sinusoid z = 25 - 5 + B sin(w t), B = min(A, accel_max /
    w^2) (error (A - B) sin(w t)), and as the causal follower, which keeps
    its own bounds and the floor (so it is a feasible point of the QP)."""
    amp, wavelength, t0 = 1.5, 30.0, 40.0
    omega = 2 * math.pi * SPEED / wavelength
    assert amp * omega ** 2 > 0.15 and amp * omega < 0.8
    tr = track(lambda x: 25.0 + amp * np.sin(2 * math.pi * x / wavelength))
    full = fl.full_preview_limit(tr, t0, accel_max=accel_max)
    causal = fl.causal_limit(tr, t0, accel_max=accel_max)
    assert_bounds(tr, full, 0.8, accel_max, fl.ALTITUDE_MIN)
    assert_bounds(tr, causal, 0.8, accel_max)
    assert causal.alt_min >= fl.ALTITUDE_MIN

    b = min(amp, accel_max / omega ** 2)
    win = tr.t >= t0
    candidate = np.sqrt(np.mean(((amp - b) * np.sin(omega * tr.t[win])) ** 2))
    # the candidate is feasible where the QP is judged: its depth keeps the
    # floor, its rate and acceleration their bounds
    assert 5.0 - (amp - b) >= fl.ALTITUDE_MIN and b * omega <= 0.8
    assert full.rms <= candidate + TOL, (full.rms, candidate)
    assert full.rms <= causal.rms + TOL, (full.rms, causal.rms)
    if accel_max == 0.15:
        assert candidate > 0.3  # a case where the bound matters


def test_causal_follower_keeps_its_bounds_over_a_step():
    """A 3 m wall at x = 120 m asks for an unbounded rate: the follower
    saturates both bounds and keeps them; its best bandwidth is the scan's
    minimum."""
    tr = track(lambda x: np.where(x < 120.0, 25.0, 22.0))
    for rate_max, accel_max in fl.BOUNDS:
        causal = fl.causal_limit(tr, 40.0, rate_max=rate_max, accel_max=accel_max)
        assert_bounds(tr, causal, rate_max, accel_max)
        assert causal.rms == min(causal.scan.values())
        assert causal.bandwidth in causal.scan
        z, _, _ = fl.follow(tr, [causal.bandwidth], rate_max=rate_max, accel_max=accel_max)
        assert np.array_equal(z[:, 0], causal.z)
        full = fl.full_preview_limit(tr, 40.0, rate_max=rate_max, accel_max=accel_max)
        assert_bounds(tr, full, rate_max, accel_max, fl.ALTITUDE_MIN)
        assert full.rms <= causal.rms


def test_campaign_seabed_orders_the_limits():
    """A random seabed of the campaign (its own generator): the full
    preview is at most the causal follower's error where that keeps the
    floor, and a larger acceleration bound, a larger feasible set, never
    gives a larger full-preview error."""
    run = seabed_campaign.draws(1, 1)[0]
    points = seabed_campaign.fractal_seabed(
        np.random.default_rng(np.random.SeedSequence(run["seabed_seed"])))
    t = np.arange(0.0, 120.0 + 0.005, 0.01)
    tr = fl.track_from_points(points, t, SPEED * t)
    lim = fl.limits(tr, 45.0)
    for (rate_max, accel_max), v in lim.items():
        assert_bounds(tr, v["full"], rate_max, accel_max, fl.ALTITUDE_MIN)
        assert_bounds(tr, v["causal"], rate_max, accel_max)
        if v["causal"].alt_min >= fl.ALTITUDE_MIN:
            assert v["full"].rms <= v["causal"].rms + TOL
    assert lim[(0.8, 0.3)]["full"].rms <= lim[(0.8, 0.15)]["full"].rms + TOL


@pytest.mark.parametrize("index", [0, 1])
def test_full_preview_qp_equals_cvxpy_model_of_it(index):
    """The QP as ``full_preview_qp`` writes it for Clarabel against the same
    problem stated in cvxpy (its own modelling and scaling, the same
    solver), written out here from the docstring's formulas, on two campaign
    seabeds at both bounds: the window's RMS agrees to 1e-7 m and both keep
    every bound."""
    import cvxpy as cp
    run = seabed_campaign.draws(2, 1)[index]
    points = seabed_campaign.fractal_seabed(
        np.random.default_rng(np.random.SeedSequence(run["seabed_seed"])))
    t = np.arange(0.0, 120.0 + 0.05, fl.DT)
    tr = fl.track_from_points(points, t, SPEED * t, z0=6.0)
    n, h, t0 = len(tr.t), tr.dt, 45.0
    idx = np.nonzero(tr.t >= t0 - 1e-9)[0]
    for rate_max, accel_max in fl.BOUNDS:
        z, v = cp.Variable(n), cp.Variable(n)
        dv = v[1:] - v[:-1]
        problem = cp.Problem(
            cp.Minimize(cp.sum_squares(z[idx] - (tr.seabed[idx] - fl.ALTITUDE_REF)) / len(idx)),
            [z[0] == tr.z0, v[0] == 0.0, z[1:] - z[:-1] == 0.5 * h * (v[1:] + v[:-1]),
             dv <= h * accel_max, dv >= -h * accel_max, v <= rate_max, v >= -rate_max,
             z <= tr.seabed - fl.ALTITUDE_MIN])
        problem.solve(solver="CLARABEL")
        assert problem.status == cp.OPTIMAL
        reference = fl._rms(tr, np.asarray(z.value), t0, fl.ALTITUDE_REF)
        full = fl.full_preview_limit(tr, t0, rate_max=rate_max, accel_max=accel_max)
        assert abs(full.rms - reference) <= 1e-7, (full.rms, reference)
        assert_bounds(tr, full, rate_max, accel_max, fl.ALTITUDE_MIN)


def test_follow_is_its_formulas_step_by_step():
    """``follow``'s in-place vectorised step against the docstring's
    recursion in plain Python floats, column by column, for three
    bandwidths and per-column bounds (as ``causal_limits`` passes them):
    equal bit for bit (the same operations in the same order)."""
    run = seabed_campaign.draws(1, 1)[0]
    points = seabed_campaign.fractal_seabed(
        np.random.default_rng(np.random.SeedSequence(run["seabed_seed"])))
    t = np.arange(0.0, 60.0 + 0.05, fl.DT)
    tr = fl.track_from_points(points, t, SPEED * t, z0=6.0)
    w = [0.1, 0.6, 2.0]
    rate_max, accel_max = [0.8, 0.8, 0.5], [0.15, 0.3, 0.15]
    z, v, a = fl.follow(tr, w, fl.ALTITUDE_REF, rate_max, accel_max)
    h = tr.dt
    for j, wj in enumerate(w):
        zj, vj = [tr.z0], [0.0]
        for k in range(len(tr.t) - 1):
            r, rd = float(tr.seabed[k]) - fl.ALTITUDE_REF, float(tr.seabed_rate[k])
            acc = min(max(wj * wj * (r - zj[k]) + 2.0 * wj * (rd - vj[k]), -accel_max[j]),
                      accel_max[j])
            vj.append(min(max(vj[k] + h * acc, -rate_max[j]), rate_max[j]))
            zj.append(zj[k] + 0.5 * h * (vj[k] + vj[k + 1]))
        assert z[:, j].tolist() == zj and v[:, j].tolist() == vj
    assert np.array_equal(a, np.diff(v, axis=0) / h)
    both = fl.causal_limits(tr, 45.0, bounds=fl.BOUNDS)
    assert [c.rms for c in both] == [fl.causal_limit(tr, 45.0, rate_max=vm, accel_max=am).rms
                                     for vm, am in fl.BOUNDS]


def test_receding_horizon_follower_between_the_limits():
    """A campaign seabed: the receding-horizon follower with 5 m and 20 m of
    exact preview keeps the bounds and the floor, so it is a feasible point
    of the full-preview QP and never beats it; with 20 m it is within 20 %
    of it (the preview covers the 10 s the bounded reference needs to turn
    round); and 5 m of preview, a quarter of the 20 m, costs it more."""
    run = seabed_campaign.draws(1, 1)[0]
    points = seabed_campaign.fractal_seabed(
        np.random.default_rng(np.random.SeedSequence(run["seabed_seed"])))
    t = np.arange(0.0, 120.0 + 0.05, fl.DT)
    tr = fl.track_from_points(points, t, SPEED * t)
    full = fl.full_preview_limit(tr, 45.0)
    short, long = (fl.preview_limit(tr, SPEED * tr.t, length, 45.0) for length in (5.0, 20.0))
    for lim in (short, long):
        assert_bounds(tr, lim, 0.8, 0.15, fl.ALTITUDE_MIN)
        assert lim.rms >= full.rms - TOL, (lim.rms, full.rms)
    assert long.rms <= 1.2 * full.rms, (long.rms, full.rms)
    assert short.rms > long.rms, (short.rms, long.rms)
    with pytest.raises(ValueError):
        fl.preview_limit(tr, SPEED * tr.t[:-1], 5.0)


def test_bottom_metrics_splits_the_altitude_error():
    """Synthetic run over a 25 m flat seabed: the depth oscillates 0.1 sin t
    around a constant reference of 20 m, so after 40 s the guidance part is
    0, the controller part and the altitude error the RMS of 0.1 sin t over
    [40, 100] s (closed form); without guidance.z_ref only rms_after_40."""
    t = np.round(np.arange(0.0, 100.0 + 0.005, 0.01), 10)
    z = 20.0 + 0.1 * np.sin(t)
    data = {"time": t, "plant.z": z, "plant.x": SPEED * t, "sonar.altitude_true": 25.0 - z,
            "guidance.z_ref": np.full_like(t, 20.0), "controller.delta": np.zeros_like(t),
            "controller.funnel_breaches": np.zeros_like(t), "guidance.mode": np.zeros_like(t)}
    m = bottom_metrics(data)
    t0, t1 = 40.0, 100.0
    exact = 0.1 * math.sqrt(0.5 - (math.sin(2 * t1) - math.sin(2 * t0)) / (4 * (t1 - t0)))
    assert m["rms_after_40"] == pytest.approx(exact, rel=2e-3)
    assert m["controller_rms"] == pytest.approx(exact, rel=2e-3)
    assert m["guidance_rms"] <= 1e-12
    del data["guidance.z_ref"]
    m2 = bottom_metrics(data)
    assert "guidance_rms" not in m2 and "controller_rms" not in m2
    assert m2["rms_after_40"] == m["rms_after_40"]


def test_seabed_from_a_run_is_the_ramp(plant_fmu):
    """bottom-ramp-up's own run: the seabed rebuilt under the vehicle is
    the ramp of SEABED_RAMP_UP (docs/sonar.md: depth - clamp(x - x0, 0,
    length) tan(slope)) at the vehicle's x on the grid."""
    from auvsim.scenarios import SCENARIOS, SEABED_RAMP_UP
    data = SCENARIOS["bottom-ramp-up"].run(plant_fmu.parent)
    tr = fl.track_from_run(data)
    x = np.interp(tr.t, data["time"], data["plant.x"])
    s = SEABED_RAMP_UP
    ramp = 25.0 - np.clip(x - s["seabed_x0"], 0.0, s["seabed_length"]) * math.tan(
        s["seabed_slope"])
    assert np.max(np.abs(tr.seabed - ramp)) <= 1e-9
    assert tr.z0 == data["plant.z"][0] and x[-1] > 200.0
