"""The closed loop in plain NumPy (python/auvsim/numpy_loop.py, a port of
crates/auv-control with the plant of python/auvsim/reference.py) against the
packaged FMUs (AuvController + AuvPlant) in the project's fmpy runner,
scenarios ``nominal`` and ``disturbed`` (90 s, 10 ms, Gauss-Seidel,
controller first) and ``nominal`` in Jacobi coupling.

The two loops share no code, only the equations; they differ in the last
bits (the plant's M^-1 f by np.linalg.solve instead of a precomputed
inverse, the estimator's 13x13 products summed in NumPy's order, the trim's
linear solves). The loop does not amplify such differences (perturbing an
FMU parameter by one ulp moves z by ~3e-13 m), so agreement to 1e-8 on
every recorded signal means the port is faithful, not merely similar. A
1 s depth dropout (the estimator's prediction, the funnel suspended and
re-armed) is compared too."""

import math

import numpy as np
import pytest
from fmpy import read_model_description
from scipy.linalg import expm

from auvsim import numpy_loop as nl
from auvsim.metrics import closed_loop_metrics
from auvsim.scenarios import CONTROLLER_OUTPUTS, PLANT_STATES, SCENARIOS

#: Largest difference accepted on z [m] and u [m/s] (docs/performance.md's brief).
TOL = 1e-6
#: Largest difference accepted on every recorded signal (m, m/s, rad, rad/s,
#: N). Measured: <= 1e-11 (delta and F_P, disturbed). Tighter than TOL on
#: purpose: z moves by only ~1e-6 m when kappa changes by 0.1 %, the
#: commands by ~1e-4, so a bound on z alone would let small porting errors
#: through.
ALL_TOL = 1e-8
CASES = [("nominal", "gauss-seidel"), ("disturbed", "gauss-seidel"), ("nominal", "jacobi"),
         ("dropout", "gauss-seidel")]


def _dropout(t):
    """z_valid false for 1 s at t = 50 s."""
    return True, not 50.0 <= t < 51.0


@pytest.fixture(scope="module")
def runs(plant_fmu, controller_fmu):
    dist = plant_fmu.parent
    out = {}
    for name, coupling in CASES:
        sc = SCENARIOS["disturbed" if name == "dropout" else name]
        system = sc.build(dist)
        if name == "dropout":
            system.signals["controller"]["z_valid"] = lambda t: _dropout(t)[1]
        fmu = system.run(sc.stop_time, sc.step, coupling)
        npy = nl.simulate(sc.stop_time, sc.step, disturbed=(name != "nominal"),
                          coupling=coupling, valid=_dropout if name == "dropout" else None)
        out[(name, coupling)] = (sc, fmu, npy)
    return out


def as_columns(r):
    """numpy_loop's result under the runner's column names (for the metrics)."""
    cols = {"time": r["t"]}
    cols.update({f"plant.{s}": r[s] for s in PLANT_STATES})
    cols.update({f"controller.{n}": r[n] for n in CONTROLLER_OUTPUTS})
    return cols


@pytest.mark.parametrize("name,coupling", CASES)
def test_numpy_loop_matches_the_fmu_loop(runs, name, coupling):
    sc, fmu, npy = runs[(name, coupling)]
    assert len(fmu) == len(npy["t"]) == round(sc.stop_time / sc.step) + 1
    assert np.max(np.abs(fmu["time"] - npy["t"])) <= 1e-12
    diffs = {f"plant.{s}": float(np.max(np.abs(fmu[f"plant.{s}"] - npy[s])))
             for s in PLANT_STATES + ["Z_H", "M_P"]}
    diffs.update({f"controller.{n}": float(np.max(np.abs(fmu[f"controller.{n}"] - npy[n])))
                  for n in CONTROLLER_OUTPUTS})
    print(f"\n{name} ({coupling}): max |z_numpy - z_fmu| = {diffs['plant.z']:.3e} m, "
          f"max |u_numpy - u_fmu| = {diffs['plant.u']:.3e} m/s")
    for k, v in diffs.items():
        print(f"  {k:28s} {v:.3e}")
    assert diffs["plant.z"] <= TOL
    assert diffs["plant.u"] <= TOL
    worst = max(diffs, key=diffs.get)
    assert diffs[worst] <= ALL_TOL, f"{worst} differs by {diffs[worst]:.3e}"


@pytest.mark.parametrize("name,coupling", CASES)
def test_both_settle_at_the_references_at_the_same_times(runs, name, coupling):
    sc, fmu, npy = runs[(name, coupling)]
    m_fmu = closed_loop_metrics(fmu, z_ref=sc.z_target)
    m_npy = closed_loop_metrics(as_columns(npy), z_ref=sc.z_target)
    print(f"\n{name} ({coupling}) settling u 2%: fmu {m_fmu['u_settle_2pct']:.2f} s, numpy "
          f"{m_npy['u_settle_2pct']:.2f} s; z 2%: fmu {m_fmu['z_settle_2pct']:.2f} s, numpy "
          f"{m_npy['z_settle_2pct']:.2f} s")
    for m in (m_fmu, m_npy):
        assert math.isfinite(m["u_settle_2pct"]) and math.isfinite(m["z_settle_2pct"])
        assert m["z_last_error"] <= 0.03 and m["funnel_breaches"] == 0
    assert abs(npy["u"][-1] - 2.0) <= 0.01 and abs(npy["z"][-1] - 20.0) <= 0.03
    assert abs(m_fmu["u_settle_2pct"] - m_npy["u_settle_2pct"]) <= 0.05
    assert abs(m_fmu["z_settle_2pct"] - m_npy["z_settle_2pct"]) <= 0.05


def test_defaults_are_read_from_the_controller_fmus_model_description(controller_fmu):
    """The port's parameters are the FMU's, from its generated XML: every
    parameter the port reads exists there with its start value."""
    md = read_model_description(str(controller_fmu))
    starts = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    defaults = nl.controller_defaults(controller_fmu)
    assert set(defaults) == set(starts)
    assert defaults["lookahead"] == float(starts["lookahead"])
    assert defaults["ideal_sensors"] is False and defaults["use_attitude_sensor"] is False


def test_covariance_prediction_matches_scipys_van_loan():
    """The estimator's covariance prediction (the series of the Lyapunov
    equation's solution over pieces of at most 100 ms) and the constant model's
    transition against scipy's matrix exponential of Van Loan's block matrix,
    from a full covariance, at 10 ms, 50 ms and 0.5 s."""
    p = nl.controller_defaults()
    model = nl.InternalModel(p)
    op, c, _ = nl.operating_point(model, 2.0, p["u_min"])
    dm = nl.DisturbanceModel(p)
    a = nl.jacobian(model, dm, op, *c)
    q = 1e-4 * (1.0 + np.arange(nl.N_STATES))
    n = nl.N_STATES
    low = np.tril(0.1 / (1.0 + np.add.outer(np.arange(n), 2 * np.arange(n))))
    p0 = low @ low.T + 1e-3 * np.eye(n)
    for h in (0.01, 0.05, 0.5):
        big = np.zeros((2 * n, 2 * n))
        big[:n, :n], big[:n, n:], big[n:, n:] = -a * h, np.diag(q) * h, a.T * h
        e = expm(big)
        ad_exact = e[n:, n:].T
        exact = ad_exact @ p0 @ ad_exact.T + ad_exact @ e[:n, n:]
        series = nl.predict_covariance(a, q, p0, h)
        gap = nl.Transition(a, q, h).apply(p0)
        scale = np.abs(exact).max()
        print(f"h = {h}: series {np.abs(series - exact).max() / scale:.1e}, transition "
              f"{np.abs(gap - exact).max() / scale:.1e} (relative)")
        assert np.abs(series - exact).max() < 1e-8 * scale
        assert np.abs(gap - exact).max() < 1e-8 * scale
