"""The native master (``auvsim.native``, ``crates/auv-bench/src/cosim/``)
against the fmpy master it is the twin of: the same systems give the same
recording, column by column, under both couplings; the first draws of the
seabed campaign give the same metrics; bad descriptions and failing FMUs are
clear errors."""

import json
import subprocess

import numpy as np
import pytest

from auvsim import native, scenarios
from auvsim import seabed_campaign as sc
from auvsim.master import Constant, Cosine, Sine

#: What "the same" means: the FMI calls are the same, so the recordings
#: are expected bit for bit; 1e-9 is the issue's bar.
TOLERANCE = 1e-9


def _largest_difference(a, b):
    assert a.dtype.names == b.dtype.names
    assert a.shape == b.shape
    return max(float(np.max(np.abs(a[n] - b[n]))) for n in a.dtype.names)


def _scenario(name):
    return scenarios.SCENARIOS[name]


@pytest.mark.parametrize("name, coupling, stop", [
    ("bottom-seamount", "gauss-seidel", 60.0),
    ("bottom-seamount", "jacobi", 20.0),
    ("vehicle-realistic", "gauss-seidel", 30.0),
    ("disturbed", "jacobi", 20.0),
])
def test_the_native_master_records_what_the_fmpy_master_records(plant_fmu, name, coupling, stop):
    system = _scenario(name).build(plant_fmu.parent)
    a = system.run(stop, 0.01, coupling)
    b = system.run(stop, 0.01, coupling, master="native")
    assert _largest_difference(a, b) <= TOLERANCE
    assert len(a.dtype.names) > 10 and np.ptp(a["plant.z"]) > 0.1, "a run that moves"


def test_the_first_seabed_draws_give_the_same_metrics_in_both_masters(plant_fmu, tmp_path):
    for run in sc.draws(2, 1):
        run = {**run, "duration": 60.0}
        fmpy = sc.run_one(run, str(plant_fmu.parent), str(tmp_path), master="fmpy")
        nat = sc.run_one(run, str(plant_fmu.parent), str(tmp_path), master="native")
        assert fmpy["failed"] is None and nat["failed"] is None, (fmpy, nat)
        assert fmpy.keys() == nat.keys()
        for k, v in fmpy.items():
            if isinstance(v, float):
                assert abs(v - nat[k]) <= TOLERANCE * max(1.0, abs(v)), (k, v, nat[k])
            else:
                assert v == nat[k], k


def test_describable_signals_are_the_functions_they_describe():
    for s in (Constant(2.0), Sine(0.3), Cosine(0.2, 1.5, 0.7)):
        assert json.loads(json.dumps(s.spec()))["kind"] in ("constant", "sine", "cosine")
    t = np.linspace(0.0, 120.0, 1201)
    assert all(Sine(0.3)(x) == 0.3 * np.sin(x) for x in t)
    assert all(Cosine(0.2, 1.5, 0.7)(x) == 0.2 * np.cos(1.5 * x + 0.7) for x in t)


def test_a_python_function_as_signal_is_refused_by_name(plant_fmu):
    system = _scenario("disturbed").build(plant_fmu.parent)
    system.signals["controller"]["z_ref"] = lambda t: 20.0
    with pytest.raises(native.NotDescribable, match="controller.z_ref"):
        system.run(1.0, 0.01, master="native")


def test_errors_name_the_fmu_the_variable_and_the_call(plant_fmu):
    system = _scenario("disturbed").build(plant_fmu.parent)
    system.record["plant"] = ["no_such_output"]
    with pytest.raises(native.NativeError, match="no variable 'plant.no_such_output'"):
        system.run(1.0, 0.01, master="native")
    system = _scenario("disturbed").build(plant_fmu.parent)
    system.start_values["plant"] = {"m": -5.0}
    with pytest.raises(native.NativeError, match=r"plant: fmi2SetReal at t = 0 returned Error"
                                                 r"(.|\n)*\bm\b"):
        system.run(1.0, 0.01, master="native")
    system = _scenario("disturbed").build(plant_fmu.parent)
    with pytest.raises(native.NativeError, match="multiple of step"):
        system.run(1.005, 0.01, master="native")


def test_the_binary_says_how_it_is_used():
    p = subprocess.run([str(native.binary()), "--help"], capture_output=True, text=True)
    assert p.returncode == 0 and "usage: auv-master [--cache DIR] SYSTEM.json OUT.npy" in p.stdout
    assert "--cache DIR" in p.stdout.split("usage:")[1].split("\n\n", 2)[2]
    p = subprocess.run([str(native.binary())], capture_output=True, text=True)
    assert p.returncode == 2 and "usage" in p.stderr
    p = subprocess.run([str(native.binary()), "-", "/dev/null"], input="{", capture_output=True,
                       text=True)
    assert p.returncode == 1 and "system description" in p.stderr


def test_several_systems_in_one_process_record_what_each_records_alone(plant_fmu):
    """``native.run_many``: two different systems (the closed loop and the
    six-FMU bottom follower, sharing AuvPlant and AuvController) in one
    ``auv-master``, each archive loaded once, record bit for bit what each
    records in a process of its own; a failing second system is reported
    as the second (index 1) with its own message, and an odd or doubly
    stdin argument list is a usage error."""
    loop = _scenario("disturbed").build(plant_fmu.parent)
    follower = _scenario("bottom-seamount").build(plant_fmu.parent)
    alone = [native.run(loop, 5.0, 0.01), native.run(follower, 10.0, 0.01)]
    together = native.run_many([(loop, 5.0, 0.01), (follower, 10.0, 0.01)])
    for a, b in zip(alone, together):
        assert _largest_difference(a, b) == 0.0
    bad = _scenario("disturbed").build(plant_fmu.parent)
    bad.start_values["plant"] = {"m": -5.0}
    with pytest.raises(native.NativeError, match=r"plant: fmi2SetReal at t = 0") as e:
        native.run_many([(loop, 1.0, 0.01), (bad, 1.0, 0.01)])
    assert e.value.index == 1 and "system1.json" not in str(e.value)
    for args in (["-", "a.npy", "-", "b.npy"], ["a.json", "a.npy", "b.json"]):
        p = subprocess.run([str(native.binary()), *args], capture_output=True, text=True)
        assert p.returncode == 2 and "usage" in p.stderr, args


def test_the_cache_unpacks_each_archive_once_for_every_process(plant_fmu, tmp_path):
    """``auv-master --cache DIR`` (``native.run_many(..., cache=DIR)``): the
    six-FMU system in two processes records bit for bit what it records
    without the cache; DIR holds one folder per distinct archive, made by
    the first process and left as it was by the second (not unpacked
    again); an archive of other bytes gets a folder of its own."""
    follower = _scenario("bottom-seamount").build(plant_fmu.parent)
    plain = native.run(follower, 5.0, 0.01)
    cache = tmp_path / "cache"
    first = native.run_many([(follower, 5.0, 0.01)], cache=cache)[0]
    folders = {p.name: p.stat().st_mtime_ns for p in cache.iterdir()}
    assert len(folders) == len(set(follower.fmus.values())) == 6, sorted(folders)
    assert not [p for p in cache.iterdir() if p.name.startswith(".")], "no partial folder left"
    seen = cache.stat().st_mtime_ns   # changes when any folder is made or removed in it
    second = native.run_many([(follower, 5.0, 0.01)], cache=cache)[0]
    assert {p.name: p.stat().st_mtime_ns for p in cache.iterdir()} == folders
    assert cache.stat().st_mtime_ns == seen, "the second process unpacked nothing"
    assert _largest_difference(plain, first) == 0.0 and _largest_difference(plain, second) == 0.0
    other = tmp_path / "AuvPlant.fmu"
    other.write_bytes(plant_fmu.read_bytes() + b"\0")   # a zip with a trailing byte: other bytes
    follower.fmus["plant"] = other
    assert _largest_difference(plain, native.run_many([(follower, 5.0, 0.01)], cache=cache)[0]) == 0.0
    assert len(list(cache.iterdir())) == 7
    # A failing second system is reported as the second with the cache too.
    bad = _scenario("bottom-seamount").build(plant_fmu.parent)
    bad.start_values["plant"] = {"m": -5.0}
    with pytest.raises(native.NativeError, match=r"plant: fmi2SetReal at t = 0") as e:
        native.run_many([(follower, 1.0, 0.01), (bad, 1.0, 0.01)], cache=cache)
    assert e.value.index == 1
    # A damaged entry is an error naming it, not a crash.
    damaged = next(p for p in cache.iterdir() if p.name.endswith(f"-{other.stat().st_size}"))
    (damaged / "modelDescription.xml").unlink()
    with pytest.raises(native.NativeError, match="has no modelDescription.xml"):
        native.run_many([(follower, 1.0, 0.01)], cache=cache)


def test_a_tabulated_reference_runs_the_same_in_both_masters(plant_fmu):
    """auvsim.flyable's runs: the depth reference as Sampled signals."""
    from auvsim import flyable
    case = flyable.Case(flyable.Manoeuvre("trapezoid", 1, 0.5, 0.3, cruise=0.0, t0=2.0),
                        recover=2.0)
    system = flyable.build(case, plant_fmu.parent)
    a = system.run(case.stop_time, flyable.STEP)
    b = system.run(case.stop_time, flyable.STEP, master="native")
    assert _largest_difference(a, b) <= TOLERANCE
    assert np.ptp(a["plant.z"]) > 0.5, "the vehicle follows the 0.83 m dive"
    short = flyable.build(case, plant_fmu.parent)
    with pytest.raises(native.NativeError, match="samples"):
        short.run(case.stop_time + 1.0, flyable.STEP, master="native")
