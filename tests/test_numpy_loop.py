"""The closed loop in plain NumPy (python/auvsim/numpy_loop.py, a port of
crates/auv-control with the plant of python/auvsim/reference.py) against the
packaged FMUs (AuvController + AuvPlant) in the project's fmpy runner,
scenarios ``nominal`` and ``disturbed`` (90 s, 10 ms, Gauss-Seidel,
controller first) and ``nominal`` in Jacobi coupling.

The two loops share no code, only the equations; they differ in the last
bits (the plant's M^-1 f by np.linalg.solve instead of a precomputed
inverse, the observer gain's Riccati solution, the trim's linear solves).
The loop does not amplify such differences (perturbing an FMU parameter by
one ulp moves z by ~3e-13 m), so agreement to 1e-6 on every recorded signal
means the port is faithful, not merely similar."""

import math

import numpy as np
import pytest
from fmpy import read_model_description
from scipy.linalg import solve_discrete_are

from auvsim import numpy_loop as nl
from auvsim.metrics import closed_loop_metrics
from auvsim.scenarios import CONTROLLER_OUTPUTS, PLANT_STATES, SCENARIOS

#: Largest difference accepted on z [m] and u [m/s] (the brief of issue #7).
TOL = 1e-6
#: Largest difference accepted on every recorded signal (m, m/s, rad, rad/s,
#: N). Measured: <= 3e-10 (delta and F_P, disturbed). Tighter than TOL on
#: purpose: z moves by only ~1e-6 m when kappa changes by 0.1 %, the
#: commands by ~1e-4, so a bound on z alone would let small porting errors
#: through.
ALL_TOL = 1e-8
CASES = [("nominal", "gauss-seidel"), ("disturbed", "gauss-seidel"), ("nominal", "jacobi")]


@pytest.fixture(scope="module")
def runs(plant_fmu, controller_fmu):
    dist = plant_fmu.parent
    out = {}
    for name, coupling in CASES:
        sc = SCENARIOS[name]
        fmu = sc.run(dist, coupling)
        npy = nl.simulate(sc.stop_time, sc.step, disturbed=(name == "disturbed"),
                          coupling=coupling)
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


def test_defaults_are_the_controller_fmus_start_values(controller_fmu):
    md = read_model_description(str(controller_fmu))
    starts = {}
    for v in md.modelVariables:
        if v.causality != "parameter":
            continue
        if v.type == "Boolean":
            starts[v.name] = v.start in (True, "true", "1", 1)
        else:
            starts[v.name] = float(v.start)
    assert set(starts) == set(nl.CONTROLLER_DEFAULTS)
    for name, value in nl.CONTROLLER_DEFAULTS.items():
        assert starts[name] == value, name


def test_doubling_riccati_matches_scipy_dare():
    p = nl.CONTROLLER_DEFAULTS
    model = nl.InternalModel(p)
    op = nl.operating_point(model, 2.0, p["u_min"])

    def dare(ad, c, q, r):
        return solve_discrete_are(ad.T, c.reshape(4, 1), q, np.array([[r]]))

    doubling = nl.observer_gain(model, p, op)
    scipy = nl.observer_gain(model, p, op, riccati=dare)
    print("\nobserver gain (doubling)", doubling, "\nobserver gain (scipy)   ", scipy)
    assert np.all(np.isfinite(doubling))
    np.testing.assert_allclose(doubling, scipy, rtol=1e-8)
