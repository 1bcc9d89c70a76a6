#!/usr/bin/env python3
"""Speed through the masters (docs/performance.md), measured in one run and printed as
a table of ratios:

* the closed loop of 100 s at 100 Hz (AuvController + AuvPlant, nominal)
  in the project's fmpy runner, OSP libcosim and Ecos (with the runners'
  per-step exchange, and Ecos stepping alone), against the same loop
  in the Rust host that loads the packaged FMUs with dlopen
  (target/release/auv-campaign): wall time, time per communication step,
  real-time factor; and the same loop written in plain Python/NumPy without
  FMI (python/auvsim/numpy_loop.py: crates/auv-control ported line by
  line, the plant of python/auvsim/reference.py with RK4 2 x 5 ms);
* one 10 ms doStep of AuvPlant against the same plant written as a
  PythonFMU FMU (dist/thirdparty/RemusVehicle.fmu, classical RK4 at 1 ms),
  both through fmpy's FMU2Slave (target: AuvPlant >= 25x faster), and
  against the plant in plain NumPy (RK4) and SciPy (solve_ivp) without FMI.

Needs `cargo xtask package`, `cargo build --release -p auv-bench --bin
auv-campaign` and `python -m auvsim export` (scripts/main.sh does all).
Usage: PYTHONPATH=python .venv/bin/python scripts/bench.py [--repeat N]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

# `--ecos-pinned` (used by main() in a child process): restrict this process
# to one core before anything loads TBB, whose default concurrency follows
# the affinity mask. Ecos steps its instances with std::execution::par
# twice per communication step; for two ~1 us FMUs the hand-off between
# TBB threads costs more than it saves.
if "--ecos-pinned" in sys.argv and hasattr(os, "sched_setaffinity"):
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "python"))

from auvsim.campaign import check_binary  # noqa: E402
from auvsim.masters import run_ecos, run_libcosim  # noqa: E402
from auvsim.scenarios import SCENARIOS  # noqa: E402

DIST = ROOT / "dist"
STEPS = 10_000
H = 0.01


def best(f, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def rust_loop(repeat):
    """100 s nominal closed loop, 20 runs in one auv-campaign process (the
    library load is paid once, as in a campaign)."""
    binary = str(check_binary())
    line = json.dumps({"index": 0, "duration": 100.0, "plant": {}, "z_h": [0, 0],
                       "m_p": [0, 0]}) + "\n"
    n = 20

    def go():
        p = subprocess.run([binary, str(DIST)], input=line * n, capture_output=True, text=True,
                           check=True)
        assert p.stdout.count("\n") == n
    return best(go, repeat) / n


def ecos_free_running(system, repeat):
    """Ecos stepping 100 s by itself (``step_for``), references as start
    values (they are constant), nothing read from Python per step; returns
    (seconds, final depth)."""
    from ecospy.EcosSimulation import EcosSimulation
    from ecospy.EcosSimulationStructure import EcosSimulationStructure
    from auvsim.masters import _connections
    params = {f"{n}::{v}": float(f(0.0)) for n, sig in system.signals.items()
              for v, f in sig.items()}
    result = {}

    def go():
        with EcosSimulationStructure() as ss:
            for name, path in system.fmus.items():
                ss.add_model(name, str(path))
            for a, av, b, bv in _connections(system):
                ss.make_real_connection(f"{a}::{av}", f"{b}::{bv}")
            ss.add_parameter_set("scenario", params)
            with EcosSimulation(structure=ss, step_size=H) as sim:
                assert sim.init(parameter_set="scenario")
                t0 = time.perf_counter()
                sim.step_for(100.0)
                result["t"] = time.perf_counter() - t0
                result["z"] = sim.get_real("plant::z")
                sim.terminate()
    times = []
    for _ in range(repeat):
        go()
        times.append(result["t"])
    return min(times), result["z"]


def numpy_closed_loop(repeat):
    """100 s nominal closed loop in plain Python/NumPy, no FMI
    (auvsim.numpy_loop.simulate, Gauss-Seidel as the fmpy runner, every
    signal recorded); returns (seconds, final depth)."""
    from auvsim.numpy_loop import simulate
    result = {}

    def go():
        result["z"] = float(simulate(100.0, H)["z"][-1])
    return best(go, repeat), result["z"]


def fmu_do_step(path: Path, inputs: dict, repeat: int, n: int = 2000):
    """Seconds per 10 ms doStep of one FMU through fmpy's FMU2Slave."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(str(path))
    unzip = extract(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    try:
        def go():
            fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                            modelIdentifier=md.coSimulation.modelIdentifier,
                            instanceName="bench")
            fmu.instantiate()
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            fmu.setReal([vr[k] for k in inputs], list(inputs.values()))
            t0 = time.perf_counter()
            for k in range(n):
                fmu.doStep(k * H, H)
            dt = time.perf_counter() - t0
            fmu.terminate()
            fmu.freeInstance()
            return dt
        return min(go() for _ in range(repeat)) / n
    finally:
        shutil.rmtree(unzip, ignore_errors=True)


def numpy_plant_step(repeat, n=500):
    """Seconds per 10 ms plant step written the way a user would in plain
    NumPy (the independent reference model of python/auvsim/reference.py,
    classical RK4, two 5 ms substeps as AuvPlant) and with SciPy's solve_ivp
    (DOP853, rtol 1e-8)."""
    import numpy as np
    from scipy.integrate import solve_ivp
    from auvsim import reference as ref
    p = ref.params()
    x0 = np.array([2.0, -0.0634, 0.0, -0.0317, 20.0, 0.0])
    args = (0.03, -0.1, 0.0, 0.0, p)

    def rk4():
        x = x0.copy()
        for _ in range(n):
            for _ in range(2):
                hs = H / 2
                k1 = ref.derivatives(x, *args)
                k2 = ref.derivatives(x + hs / 2 * k1, *args)
                k3 = ref.derivatives(x + hs / 2 * k2, *args)
                k4 = ref.derivatives(x + hs * k3, *args)
                x = x + hs / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    def ivp():
        x = x0.copy()
        for _ in range(n):
            x = solve_ivp(lambda t, y: ref.derivatives(y, *args), (0.0, H), x, method="DOP853",
                          rtol=1e-8, atol=1e-10).y[:, -1]
    return best(rk4, repeat) / n, best(ivp, repeat) / n


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="take the best of N runs (default 3)")
    ap.add_argument("--ecos-pinned", action="store_true",
                    help="only time Ecos stepping alone, on one core; print JSON (used internally)")
    args = ap.parse_args()
    system = SCENARIOS["nominal"].build(DIST)
    if args.ecos_pinned:
        free, z = ecos_free_running(system, args.repeat)
        print(json.dumps({"seconds": free, "z": z}))
        return
    rows = [("Rust host (dlopen, C ABI)", rust_loop(args.repeat))]
    rows.append(("fmpy runner (Gauss-Seidel)", best(lambda: system.run(100.0, H), args.repeat)))
    rows.append(("OSP libcosim (libcosimpy)", best(lambda: run_libcosim(system, 100.0, H),
                                                   args.repeat)))
    rows.append(("Ecos (ecospy)", best(lambda: run_ecos(system, 100.0, H), args.repeat)))
    numpy_wall, numpy_z = numpy_closed_loop(args.repeat)
    rows.append(("plain NumPy, no FMI (auvsim.numpy_loop)", numpy_wall))
    base = rows[0][1]
    print("\nclosed loop, 100 s at 100 Hz (10,000 steps of two FMUs), best of", args.repeat)
    print("| master | wall | per step | real-time factor | / Rust host |")
    print("|---|---|---|---|---|")
    for name, wall in rows:
        print(f"| {name} | {wall * 1e3:.1f} ms | {wall / STEPS * 1e6:.2f} µs | "
              f"{100.0 / wall:.0f} | {wall / base:.1f} |")
    free, z = ecos_free_running(system, args.repeat)
    print(f"| Ecos, stepping alone (step_for, no per-step Python) | {free * 1e3:.1f} ms | "
          f"{free / STEPS * 1e6:.2f} µs | {100.0 / free:.0f} | {free / base:.1f} |")
    pinned = json.loads(subprocess.run(
        [sys.executable, __file__, "--ecos-pinned", "--repeat", str(args.repeat)],
        capture_output=True, text=True, check=True).stdout.strip().splitlines()[-1])
    print(f"| Ecos, stepping alone, process on one core (TBB runs the instances inline) | "
          f"{pinned['seconds'] * 1e3:.1f} ms | {pinned['seconds'] / STEPS * 1e6:.2f} µs | "
          f"{100.0 / pinned['seconds']:.0f} | {pinned['seconds'] / base:.1f} |")
    print(f"\nEcos target: 100 s loop <= 30 ms: measured {pinned['seconds'] * 1e3:.1f} ms stepping "
          f"alone on one core (final z = {pinned['z']:.4f} m), {free * 1e3:.1f} ms on every core "
          f"(final z = {z:.4f} m), {dict(rows)['Ecos (ecospy)'] * 1e3:.1f} ms with the runner's "
          "per-step reads")
    fmpy_wall = dict(rows)["fmpy runner (Gauss-Seidel)"]
    print(f"plain NumPy closed loop: {numpy_wall * 1e3:.0f} ms for 100 s (final z = "
          f"{numpy_z:.4f} m), {numpy_wall / base:.0f}x the Rust host, "
          f"{numpy_wall / fmpy_wall:.1f}x the fmpy runner")

    plant = fmu_do_step(DIST / "AuvPlant.fmu", {"F_P": 0.03, "delta": -0.1}, args.repeat)
    third = DIST / "thirdparty" / "RemusVehicle.fmu"
    if not third.exists():
        sys.exit(f"{third} is missing: run `python -m auvsim export`")
    python_plant = fmu_do_step(third, {"propeller_force": 0.03, "elevator_angle": -0.1},
                               args.repeat, n=400)
    print("\none 10 ms doStep through fmpy's FMU2Slave")
    print("| plant | per doStep | ratio |")
    print("|---|---|---|")
    print(f"| AuvPlant (Rust, RK4 2 x 5 ms) | {plant * 1e6:.2f} µs | 1 |")
    print(f"| RemusVehicle (PythonFMU, RK4 10 x 1 ms) | {python_plant * 1e6:.1f} µs | "
          f"{python_plant / plant:.0f} |")
    rk4, ivp = numpy_plant_step(args.repeat)
    print(f"| the same plant in plain NumPy (RK4 2 x 5 ms, no FMI) | {rk4 * 1e6:.1f} µs | "
          f"{rk4 / plant:.0f} |")
    print(f"| the same plant with SciPy solve_ivp (DOP853, rtol 1e-8, no FMI) | {ivp * 1e6:.0f} µs | "
          f"{ivp / plant:.0f} |")
    print(f"\ntarget: AuvPlant >= 25x faster per doStep: measured {python_plant / plant:.0f}x")


if __name__ == "__main__":
    main()
