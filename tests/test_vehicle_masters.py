"""The four-FMU vehicle (docs/devices.md) in every master: the project's fmpy
runner, OSP libcosim and Ecos through their APIs, and the SSP archive and
OSP-IS configuration written by `python -m auvsim export` (AuvVehicle.ssp,
osp-vehicle/) in libcosim, Ecos and fmpy.ssp.

libcosim and Ecos couple Jacobi-style; with the runner in the same coupling
every FMU output agrees bit for bit, with the noisy sensor too (its noise is
a function of seed and sample index only). Connected inputs are not
compared: Ecos reports an input after the post-step transfer, i.e. the value
for the next step."""

from pathlib import Path

import numpy as np
import pytest
from libcosim_run import plant_depth
from fmpy import read_model_description

from auvsim.masters import MASTERS, run_ecos, run_libcosim
from auvsim.scenarios import SCENARIOS

ROOT = Path(__file__).resolve().parent.parent
N = 9000


def outputs(system):
    """Recorded columns that are FMU outputs."""
    names = []
    for inst, path in system.fmus.items():
        causality = {v.name: v.causality for v in read_model_description(str(path)).modelVariables}
        names += [f"{inst}.{v}" for v in system.record[inst] if causality[v] == "output"]
    return names


@pytest.fixture(scope="module")
def dist(plant_fmu):
    d = plant_fmu.parent
    for name in ("AuvThruster", "AuvDepthSensor"):
        if not (d / f"{name}.fmu").exists():
            pytest.fail(f"{d / name}.fmu is missing: run `cargo xtask package`")
    return d


@pytest.mark.parametrize("scenario", ["vehicle-ideal", "vehicle-realistic"])
@pytest.mark.parametrize("master", list(MASTERS))
def test_master_agrees_with_fmpy_in_the_same_coupling(dist, scenario, master):
    system = SCENARIOS[scenario].build(dist)
    ref = system.run(90.0, 0.01, "jacobi")[1:]
    other = MASTERS[master](system, 90.0, 0.01)
    columns = outputs(system)
    assert len(columns) >= 20 and len(ref) == len(other) == N
    worst = max(float(np.max(np.abs(ref[c] - other[c]))) for c in columns)
    print(scenario, master, "largest output difference", worst)
    assert worst <= 1e-9


@pytest.fixture(scope="module")
def undisturbed(dist):
    """The SSP's scenario through the masters' APIs (SSP 1.0 has no signal
    sources: no disturbances)."""
    realistic = SCENARIOS["vehicle-realistic"].build(dist)
    realistic.signals.pop("plant")
    off = _ssp_set(dist, "sensor-off")
    return {"libcosim": run_libcosim(realistic, 90.0, 0.01),
            "libcosim-sensor-off": run_libcosim(off, 90.0, 0.01),
            "ecos-realistic": run_ecos(realistic, 90.0, 0.01),
            "ecos-sensor-off": run_ecos(off, 90.0, 0.01)}


def _libcosim_z(make):
    return plant_depth(make, N)


def test_vehicle_ssp_has_four_components(exported):
    from fmpy.ssp.ssd import read_ssd
    ssd = read_ssd(str(exported / "AuvVehicle.ssp"))  # validated against the SSP 1.0 XSD
    assert {c.name for c in ssd.system.elements} == {"controller", "thruster", "plant", "sensor"}
    assert len(ssd.system.connections) == 12


def test_vehicle_ssp_runs_in_libcosim_at_its_own_step(exported, undisturbed, tmp_path):
    """The default system with the step from the archive's annotation (no
    step given), and the `sensor-off` variant from its .ssd path."""
    from libcosimpy.CosimExecution import CosimExecution
    from auvsim.structure import variant_directory
    z = _libcosim_z(lambda: CosimExecution.from_ssp_file(str(exported / "AuvVehicle.ssp")))
    assert np.max(np.abs(z - undisturbed["libcosim"]["plant.z"])) <= 1e-9
    d = variant_directory(exported / "AuvVehicle.ssp", "sensor-off", tmp_path / "v")
    z = _libcosim_z(lambda: CosimExecution.from_ssp_file(str(d / "sensor-off.ssd")))
    assert np.max(np.abs(z - undisturbed["libcosim-sensor-off"]["plant.z"])) <= 1e-9


def test_vehicle_osp_is_runs_in_libcosim(exported, undisturbed):
    from libcosimpy.CosimExecution import CosimExecution
    osp = exported / "osp-vehicle"
    assert (osp / "AuvThruster_OspModelDescription.xml").exists()
    assert (osp / "AuvDepthSensor_OspModelDescription.xml").exists()
    z = _libcosim_z(lambda: CosimExecution.from_osp_config_file(str(osp)))
    assert np.max(np.abs(z - undisturbed["libcosim"]["plant.z"])) <= 1e-9


@pytest.mark.parametrize("parameter_set", ["realistic", "sensor-off"])
def test_vehicle_ssp_runs_in_ecos(exported, undisturbed, parameter_set, tmp_path):
    """Ecos reads only SystemStructure.ssd: the variant from a directory
    where it is that file (auvsim.structure.variant_directory)."""
    from ecospy.EcosSimulation import EcosSimulation
    from auvsim.structure import variant_directory
    source = exported / "AuvVehicle.ssp"
    if parameter_set != "realistic":
        source = variant_directory(source, parameter_set, tmp_path / "v")
    z = np.empty(N)
    with EcosSimulation(ssp_path=str(source), step_size=0.01) as sim:
        assert sim.init(parameter_set=parameter_set)
        for k in range(N):
            sim.step()
            z[k] = sim.get_real("plant::z")
        sigma = sim.get_real("sensor::sigma_z")
        sim.terminate()
    assert sigma == (0.0 if parameter_set == "sensor-off" else 0.01)
    assert np.max(np.abs(z - undisturbed[f"ecos-{parameter_set}"]["plant.z"])) <= 1e-9


@pytest.mark.parametrize("parameter_set", ["realistic", "sensor-off"])
def test_vehicle_ssp_runs_in_fmpy_ssp(exported, parameter_set, tmp_path):
    """fmpy.ssp applies no binding; it takes a parameter set as an
    argument: the archive's `resources/<set>.ssv` (qualified names). It
    starts every connector at 0."""
    import zipfile
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssv
    with zipfile.ZipFile(exported / "AuvVehicle.ssp") as zf:
        ssv = zf.extract(f"resources/{parameter_set}.ssv", tmp_path)
    r = simulate_ssp(str(exported / "AuvVehicle.ssp"), stop_time=90.0, step_size=0.01,
                     parameter_set=read_ssv(ssv))
    z = r["plant.z"]
    assert np.isfinite(z).all()
    bound = 0.3 if parameter_set == "realistic" else 0.02
    assert np.max(np.abs(z[r["time"] >= 80.0] - 20.0)) <= bound
    if parameter_set == "sensor-off":
        assert np.array_equal(r["sensor.z_meas"][1:], r["plant.z"][:-1])


def test_ssp_default_set_matches_the_sensor_defaults(dist):
    from auvsim.scenarios import VEHICLE_SSP_PARAMETER_SETS
    starts = {v.name: float(v.start) for v in
              read_model_description(str(dist / "AuvDepthSensor.fmu")).modelVariables
              if v.causality == "parameter" and v.type == "Real"}
    for name, value in VEHICLE_SSP_PARAMETER_SETS["realistic"]["sensor"].items():
        assert starts[name] == value, name


def _ssp_set(dist, name):
    """The four-FMU system as dist/AuvVehicle.ssp's parameter set ``name``
    describes it (no disturbances: SSP 1.0 has no signal sources)."""
    from auvsim.scenarios import VEHICLE_SSP_PARAMETER_SETS
    system = SCENARIOS["vehicle-realistic"].build(dist)
    system.signals.pop("plant")
    values = VEHICLE_SSP_PARAMETER_SETS[name]
    system.start_values["sensor"] = dict(values["sensor"])
    system.start_values["controller"].update(values["controller"])
    return system


def test_every_vehicle_system_keeps_its_funnels_in_both_couplings(dist):
    """Both couplings (docs/controller.md §13): every four-FMU scenario and both parameter sets of
    the SSP archive, Gauss-Seidel and Jacobi (what libcosim, Ecos and
    OMSimulator use), 90 s in the native master: no funnel breach, and with
    exact measurements no hunting of the thrust command after 40 s (a Jacobi
    chain adds a step of delay per link; before the speed law filtered its
    disturbance estimate, vehicle-ideal breached 42 times there with the
    command's deviation at 27 N)."""
    from auvsim import native
    systems = {name: SCENARIOS[name].build(dist)
               for name in ("vehicle-ideal", "vehicle-thruster", "vehicle-sensor",
                            "vehicle-realistic", "vehicle-ahrs")}
    systems.update({f"ssp {s}": _ssp_set(dist, s) for s in ("realistic", "sensor-off")})
    exact = {"vehicle-ideal", "vehicle-thruster", "ssp sensor-off"}
    jobs = [(name, coupling) for name in systems for coupling in ("gauss-seidel", "jacobi")]
    runs = native.run_many([(systems[name], 90.0, 0.01, coupling) for name, coupling in jobs])
    failures = []
    for (name, coupling), d in zip(jobs, runs):
        breaches = int(d["controller.funnel_breaches"][-1])
        hunting = float(np.std(d["controller.F_P"][d["time"] >= 40.0]))
        print(f"{name} {coupling}: breaches {breaches}, F_P std after 40 s {hunting:.3f} N")
        if breaches or (name in exact and hunting > 1.0):
            failures.append((name, coupling, breaches, hunting))
    assert not failures, failures
