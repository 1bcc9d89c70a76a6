"""Memory and threads at the C boundary (issue "Hardening the FMI boundary"),
through the standalone C host tests/c/fmi_host.c (its own FMI 2.0 typedefs,
dlopen/dlsym, compiled here with gcc -Wall -Wextra -Werror):

* ``cycles`` under valgrind memcheck for each FMU: Instantiate,
  SetupExperiment, Enter/ExitInitializationMode, 10 DoStep, GetReal of every
  Real output, FMU state get/serialise/de-serialise/set/free (restored
  outputs and the repeated step bit-identical), a refused DoStep from a wrong
  communication point (fmi2Error, one error message), Reset, the run again
  (bit-identical), Terminate, FreeInstance, dlclose; zero memcheck errors and
  zero definitely/indirectly/possibly lost bytes. FMI_MEMCHECK_CYCLES sets
  the count (default 500 for the plant, a tenth of it for the controller,
  whose initialisation designs the estimator); scripts/memcheck.sh runs
  10,000 (the controller 1000);
* ``threads`` natively: 8 instances stepped concurrently in 8 pthreads give
  every output after every step bit-identical to the same runs done one
  after another, and distinct inputs give distinct trajectories; AuvPlant
  also under helgrind (AuvController is not: helgrind reports the relaxed
  atomic of compiler_builtins' fma dispatch, a false positive; see
  scripts/memcheck.sh);
* ``pair``: both FMUs in one process, dlopen'ed RTLD_LOCAL and RTLD_GLOBAL.
  In both modes dlsym(handle, ...) resolves each library's own fmi2*
  functions (distinct pointers, dladdr names the right file); only the
  process-wide scope differs (RTLD_DEFAULT finds nothing with RTLD_LOCAL,
  the first-loaded library, the plant, with RTLD_GLOBAL). The closed loop
  runs without a message and ends at the same depth, bit for bit, in both
  modes and in the project's fmpy master (Gauss-Seidel, controller first).
"""

import math
import os
import shutil
import subprocess
import zipfile
from dataclasses import dataclass
from pathlib import Path

import pytest
from fmpy import read_model_description

ROOT = Path(__file__).resolve().parent.parent
HARNESS_SRC = ROOT / "tests" / "c" / "fmi_host.c"
CYCLES = int(os.environ.get("FMI_MEMCHECK_CYCLES", "500"))
#: AuvController's initialisation designs its estimator (0.2 s per cycle under
#: memcheck): a tenth of the cycles (scripts/memcheck.sh runs 1000).
CYCLES_BY_FMU = {"plant": CYCLES, "controller": max(1, CYCLES // 10)}
THREADS, THREAD_STEPS = 8, 2000
PAIR_STEPS = 3000  # 30 s of the nominal closed loop
MEMCHECK = ["valgrind", "--tool=memcheck", "--leak-check=full",
            "--show-leak-kinds=definite,indirect,possible",
            "--errors-for-leak-kinds=definite,indirect,possible",
            "--error-exitcode=1", "--track-origins=yes", "--keep-debuginfo=yes"]
needs_valgrind = pytest.mark.skipif(
    shutil.which("valgrind") is None,
    reason="valgrind is not installed (Debian package 'valgrind', installed by scripts/setup.sh)")


@pytest.fixture(scope="session")
def harness(tmp_path_factory):
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.fail("gcc not found: scripts/setup.sh installs it")
    exe = tmp_path_factory.mktemp("fmi_host") / "fmi_host"
    proc = subprocess.run([gcc, "-O1", "-g", "-Wall", "-Wextra", "-Werror", "-pthread",
                           "-o", str(exe), str(HARNESS_SRC), "-ldl"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, f"gcc failed:\n{proc.stderr}"
    return exe


@dataclass
class Lib:
    name: str
    so: Path
    guid: str
    outputs: list[int]   # every Real output VR
    first_input: int     # the first Real input VR
    vr: dict[str, int]


def _lib(fmu, tmp_path_factory):
    md = read_model_description(str(fmu))
    dest = tmp_path_factory.mktemp(md.modelName)
    with zipfile.ZipFile(fmu) as z:
        z.extractall(dest)
    real = [v for v in md.modelVariables if v.type == "Real"]
    so = dest / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
    assert so.is_file(), f"{fmu} has no {so.relative_to(dest)}"
    return Lib(md.modelName, so, md.guid,
               [v.valueReference for v in real if v.causality == "output"],
               next(v.valueReference for v in real if v.causality == "input"),
               {v.name: v.valueReference for v in real})


@pytest.fixture(scope="session")
def libs(plant_fmu, controller_fmu, tmp_path_factory):
    return {"plant": _lib(plant_fmu, tmp_path_factory),
            "controller": _lib(controller_fmu, tmp_path_factory)}


def _csv(values):
    return ",".join(str(v) for v in values)


def _keys(stdout):
    """The host's ``key=value`` output (several pairs per line allowed)."""
    out = {}
    for line in stdout.splitlines():
        for token in line.split():
            if "=" in token:
                k, v = token.split("=", 1)
                out[k] = v
    return out


def _run(cmd, timeout):
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True,
                          timeout=timeout)
    return proc, _keys(proc.stdout)


def _thread_values():
    return _csv(1.0 + i / THREADS for i in range(THREADS))


@needs_valgrind
@pytest.mark.parametrize("which", ["plant", "controller"])
def test_cycles_under_memcheck_leak_nothing_and_touch_no_invalid_memory(
        harness, libs, which, tmp_path):
    lib = libs[which]
    cycles = CYCLES_BY_FMU[which]
    log = tmp_path / "memcheck.log"
    proc, keys = _run(MEMCHECK + [f"--log-file={log}", harness, "cycles", lib.so, lib.guid,
                                  cycles, _csv(lib.outputs), f"{lib.first_input}=1.5"],
                      timeout=900)
    report = log.read_text()
    context = f"{lib.name}: exit {proc.returncode}\n{proc.stderr}\n{report}"
    assert proc.returncode == 0, context
    assert keys.get("result") == "ok" and keys.get("cycles") == str(cycles), context
    assert int(keys["outputs"]) == len(lib.outputs) > 0
    # one refused step per cycle at least went through the logger
    assert int(keys["messages_logged"]) >= cycles
    assert "ERROR SUMMARY: 0 errors" in report, context
    assert ("All heap blocks were freed" in report
            or "definitely lost: 0 bytes" in report), context
    for kind in ("definitely", "indirectly", "possibly"):
        lost = [line for line in report.splitlines() if f"{kind} lost:" in line]
        assert all(f"{kind} lost: 0 bytes" in line for line in lost), context


@pytest.mark.parametrize("which", ["plant", "controller"])
def test_concurrent_instances_are_bit_identical_to_sequential_runs(harness, libs, which):
    lib = libs[which]
    proc, keys = _run([harness, "threads", lib.so, lib.guid, THREADS, THREAD_STEPS,
                       _csv(lib.outputs), lib.first_input, _thread_values()], timeout=300)
    context = f"{lib.name}: exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    assert proc.returncode == 0, context
    assert keys["result"] == "ok" and keys["mismatched_runs"] == "0", context
    assert int(keys["compared_doubles"]) == THREADS * THREAD_STEPS * len(lib.outputs)
    # every thread's input reached its model: 8 inputs, 8 different runs
    assert keys["distinct_trajectories"] == str(THREADS), context


@needs_valgrind
def test_plant_instances_in_threads_have_no_race_under_helgrind(harness, libs, tmp_path):
    lib = libs["plant"]
    log = tmp_path / "helgrind.log"
    proc, keys = _run(["valgrind", "--tool=helgrind", "--error-exitcode=1",
                       f"--log-file={log}", harness, "threads", lib.so, lib.guid, THREADS, 200,
                       _csv(lib.outputs), lib.first_input, _thread_values()], timeout=300)
    report = log.read_text()
    assert proc.returncode == 0 and keys.get("result") == "ok", f"{proc.stderr}\n{report}"
    assert "ERROR SUMMARY: 0 errors" in report, report


@pytest.fixture(scope="session")
def pairs(harness, libs):
    plant, ctrl = libs["plant"], libs["controller"]
    runs = {}
    for scope in ("local", "global"):
        proc, keys = _run([harness, f"--{scope}", "pair", plant.so, plant.guid, ctrl.so,
                           ctrl.guid, PAIR_STEPS,
                           _csv(plant.vr[n] for n in ("F_P", "delta", "u", "z")),
                           _csv(ctrl.vr[n] for n in ("u", "z", "F_P", "delta"))], timeout=300)
        runs[scope] = (proc, keys)
    return runs


@pytest.mark.parametrize("scope", ["local", "global"])
def test_both_fmus_in_one_process_resolve_their_own_functions(pairs, scope):
    proc, keys = pairs[scope]
    context = f"exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    assert proc.returncode == 0 and keys["result"] == "ok", context
    assert keys["scope"] == f"RTLD_{scope.upper()}"
    assert keys["plant_fmi2DoStep"] != keys["controller_fmi2DoStep"], context
    assert keys["dostep_pointers_differ"] == "1"
    # every one of the 18 functions the host uses, not only fmi2DoStep
    assert keys["functions_checked"] == "18"
    assert keys["all_pointers_differ"] == "1" and keys["all_resolved_in_own_library"] == "1"
    # The process-wide scope is what differs: a host using RTLD_DEFAULT would
    # get nothing (RTLD_LOCAL) or the first-loaded FMU for both (RTLD_GLOBAL).
    assert keys["default_scope_fmi2DoStep"] == {"local": "none", "global": "plant"}[scope]
    z = float(keys["final_z"])
    assert math.isfinite(z) and 15.0 < z < 25.0, context  # diving to z_ref = 20 m
    assert keys["errors_plant"] == "0" and keys["errors_controller"] == "0"


def test_both_fmus_in_one_process_match_the_fmpy_master_bit_for_bit(pairs, plant_fmu):
    from auvsim.scenarios import _closed_loop
    z = {scope: float.fromhex(keys["final_z_hex"]) for scope, (_, keys) in pairs.items()}
    assert z["local"] == z["global"]
    # The C host sets no parameters: the same loop with the controller at its
    # defaults (not the paper's ideal_sensors), stepped by the fmpy master.
    loop = _closed_loop(controller_start={"ideal_sensors": False})(plant_fmu.parent)
    data = loop.run(PAIR_STEPS * 0.01, 0.01)
    assert data["time"][-1] == pytest.approx(PAIR_STEPS * 0.01)
    assert float(data["plant.z"][-1]).hex() == float(z["local"]).hex()
    assert float(data["plant.u"][-1]) == float(pairs["local"][1]["final_u"])
