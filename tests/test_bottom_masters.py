"""The six-FMU bottom follower (docs/guidance.md) in every master: the project's
fmpy runner, OSP libcosim and Ecos through their APIs (Jacobi: every output
bit for bit), and the SSP archive and OSP-IS configuration written by
`python -m auvsim export` (AuvBottomFollower.ssp, osp-bottom/) in
libcosim, Ecos and fmpy.ssp. The files carry Real values only (Ecos
mis-reads others): the loop without the valid flags (AuvSonar's 0 is no
echo) and the controller's shaper_bandwidth = 0 for shape_reference =
false."""

import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from libcosim_run import plant_depth

from auvsim.masters import MASTERS, run_ecos, run_libcosim
from auvsim.scenarios import (ALTIMETER_PARAMETERS, BOTTOM_SSP_PARAMETER_SETS, _bottom,
                              bottom_file_system)

N = 9000


@pytest.fixture(scope="module")
def dist(plant_fmu):
    return plant_fmu.parent


def outputs(system):
    names = []
    for inst, path in system.fmus.items():
        causality = {v.name: v.causality for v in read_model_description(str(path)).modelVariables}
        names += [f"{inst}.{v}" for v in system.record.get(inst, []) if causality[v] == "output"]
    return names


@pytest.mark.parametrize("master", list(MASTERS))
def test_the_six_fmus_agree_bit_for_bit_in_every_master(dist, master):
    """With the paper's disturbances (applied before every step)."""
    system = _bottom(flags=False)(dist)
    ref = system.run(90.0, 0.01, "jacobi")[1:]
    other = MASTERS[master](system, 90.0, 0.01)
    columns = outputs(system)
    assert len(columns) >= 30 and len(ref) == len(other) == N
    worst = max(float(np.max(np.abs(ref[c] - other[c]))) for c in columns)
    assert worst == 0.0, worst
    assert abs(other["sonar.altitude_true"][-1] - 5.0) < 0.1


def _with_set(dist, name):
    system = bottom_file_system(dist)
    for inst, values in BOTTOM_SSP_PARAMETER_SETS[name].items():
        system.start_values[inst].update(values)
    return system


@pytest.fixture(scope="module")
def api(dist):
    """The files' systems through the masters' APIs."""
    return {(m, s): f(_with_set(dist, s), 90.0, 0.01)
            for m, f in (("libcosim", run_libcosim), ("ecos", run_ecos))
            for s in BOTTOM_SSP_PARAMETER_SETS}


def test_the_shaper_bandwidth_switch_is_shape_reference_false(dist):
    """The Real switch of the files gives the run of the Boolean one."""
    a = bottom_file_system(dist)
    b = bottom_file_system(dist)
    b.start_values["controller"] = {"shape_reference": False}
    da, db = a.run(30.0, 0.01, "jacobi"), b.run(30.0, 0.01, "jacobi")
    assert np.array_equal(da["plant.z"], db["plant.z"])


def test_ssp_has_six_components_and_real_connections(exported):
    from fmpy.ssp.ssd import read_ssd
    ssd = read_ssd(str(exported / "AuvBottomFollower.ssp"))  # validated against the XSD
    assert {c.name for c in ssd.system.elements} == {
        "sonar", "guidance", "controller", "thruster", "plant", "sensor"}
    assert len(ssd.system.connections) == 23


@pytest.mark.parametrize("parameter_set", list(BOTTOM_SSP_PARAMETER_SETS))
def test_ssp_runs_in_libcosim(exported, api, parameter_set, tmp_path):
    from libcosimpy.CosimExecution import CosimExecution
    from auvsim.structure import variant_directory
    source = exported / "AuvBottomFollower.ssp"
    if parameter_set == "flat":
        make = lambda: CosimExecution.from_ssp_file(str(source))  # noqa: E731
    else:
        d = variant_directory(source, parameter_set, tmp_path / "v")
        make = lambda: CosimExecution.from_ssp_file(str(d / f"{parameter_set}.ssd"))  # noqa: E731
    z = plant_depth(make, N)
    assert np.array_equal(z, api[("libcosim", parameter_set)]["plant.z"])


def test_osp_is_runs_in_libcosim(exported, api):
    from libcosimpy.CosimExecution import CosimExecution
    z = plant_depth(lambda: CosimExecution.from_osp_config_file(str(exported / "osp-bottom")), N)
    assert np.array_equal(z, api[("libcosim", "flat")]["plant.z"])


@pytest.mark.parametrize("parameter_set", list(BOTTOM_SSP_PARAMETER_SETS))
def test_ssp_runs_in_ecos(exported, api, parameter_set, tmp_path):
    from ecospy.EcosSimulation import EcosSimulation
    from auvsim.structure import variant_directory
    source = exported / "AuvBottomFollower.ssp"
    if parameter_set != "flat":
        source = variant_directory(source, parameter_set, tmp_path / "v")
    z = np.empty(N)
    with EcosSimulation(ssp_path=str(source), step_size=0.01) as sim:
        assert sim.init(parameter_set=parameter_set)
        for k in range(N):
            sim.step()
            z[k] = sim.get_real("plant::z")
        sim.terminate()
    assert np.array_equal(z, api[("ecos", parameter_set)]["plant.z"])


def test_ssp_runs_in_fmpy_ssp(exported, tmp_path):
    """fmpy.ssp takes the set as an argument and starts every connector at
    0 (so its run differs from the others'); the vehicle still settles at
    5 m above the seabed."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssv
    with zipfile.ZipFile(exported / "AuvBottomFollower.ssp") as zf:
        ssv = zf.extract("resources/flat.ssv", tmp_path)
    r = simulate_ssp(str(exported / "AuvBottomFollower.ssp"), stop_time=90.0, step_size=0.01,
                     parameter_set=read_ssv(ssv))
    a = r["sonar.altitude_true"]
    assert np.isfinite(a).all()
    assert np.max(np.abs(a[r["time"] >= 80.0] - 5.0)) <= 0.1


def test_the_echo_sounder_ssp_runs_in_fmpy_ssp(exported, tmp_path):
    """dist/AuvEchoSounderFollower.ssp: EchoSounder (a third-party
    PythonFMU single-beam altimeter, no valid flag, 0 for no echo) in
    AuvSonar's place, mapped by ALTIMETER_CONNECTIONS, over the 10 deg ramp
    of its ``ramp`` set: fmpy.ssp runs the six components and the vehicle
    follows the ramp at 5 m (the true altitude over the sounder's seabed
    within 1 m of it after 40 s, where the ramp's foot is seen by one beam
    only when the vehicle is over it, and within 0.3 m on the ramp from x =
    120 m)."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssd, read_ssv
    path = exported / "AuvEchoSounderFollower.ssp"
    ssd = read_ssd(str(path))  # validated against the XSD
    assert {c.name for c in ssd.system.elements} == {
        "altimeter", "guidance", "controller", "thruster", "plant", "sensor"}
    with zipfile.ZipFile(path) as zf:
        ssv = zf.extract("resources/ramp.ssv", tmp_path)
    r = simulate_ssp(str(path), stop_time=110.0, step_size=0.01, parameter_set=read_ssv(ssv))
    late = r["time"] >= 40.0
    assert np.isfinite(r["plant.z"]).all()
    p = ALTIMETER_PARAMETERS
    seabed = 25.0 - np.tan(np.radians(p["ramp_slope_deg"])) * np.maximum(
        r["plant.x"] - p["ramp_start"], 0.0)
    altitude = seabed - r["plant.z"]
    assert np.max(np.abs(altitude[late] - 5.0)) <= 1.0, "at the ramp's foot"
    assert np.max(np.abs(altitude[r["plant.x"] >= 120.0] - 5.0)) <= 0.3, "on the ramp"
    assert r["plant.x"][-1] > 150.0 and r["plant.z"][-1] < 15.0, "up the ramp"


def test_the_files_sets_keep_their_funnels_in_both_couplings(dist):
    """Every shipped six-FMU file under both couplings (docs/controller.md §13): each parameter set of
    dist/AuvBottomFollower.ssp (the system the runner builds from it, as the
    tests above compare with libcosim and Ecos), Gauss-Seidel and Jacobi,
    90 s in the native master: no funnel breach, and the altitude within
    10 cm of 5 m at the end."""
    from auvsim import native
    jobs = [(s, c) for s in BOTTOM_SSP_PARAMETER_SETS for c in ("gauss-seidel", "jacobi")]
    runs = native.run_many([(_with_set(dist, s), 90.0, 0.01, c) for s, c in jobs])
    for (name, coupling), d in zip(jobs, runs):
        breaches = int(d["controller.funnel_breaches"][-1])
        print(f"{name} {coupling}: breaches {breaches}, "
              f"final altitude {d['sonar.altitude_true'][-1]:.3f} m")
        assert breaches == 0, (name, coupling)
        assert abs(d["sonar.altitude_true"][-1] - 5.0) < 0.1, (name, coupling)
