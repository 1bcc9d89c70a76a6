"""Command line: ``python -m auvsim {list,export,run}``."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any, Iterable

import numpy as np
import numpy.typing as npt

from .metrics import bottom_metrics, bottom_table, closed_loop_metrics, markdown_table
from .plots import PLOTS
from .scenarios import SCENARIOS

ROOT = Path(__file__).resolve().parents[2]


def _real_setting(text: str) -> tuple[str, float]:
    """``NAME=VALUE`` of ``campaign --set``."""
    name, sep, value = text.partition("=")
    try:
        if not sep or not name:
            raise ValueError
        return name.strip(), float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected NAME=VALUE with a number, got {text!r}") from None


def _known(arg: str | None) -> bool | list[str]:
    """``campaign --known-model [NAMES]``: all (True), none, or the names."""
    if arg is None:
        return False
    return True if arg == "all" else [n for n in arg.split(",") if n]


def write_csv(data: npt.NDArray[Any], path: Path) -> None:
    assert data.dtype.names is not None  # a structured recording
    names = list(data.dtype.names)
    np.savetxt(path, np.column_stack([data[n] for n in names]), delimiter=",",
               header=",".join(names), comments="", fmt="%.17g")


def run(names: Iterable[str], dist: Path, out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    table, bottom = {}, {}
    for name in names:
        sc = SCENARIOS[name]
        t0 = time.perf_counter()
        data = sc.run(dist)
        wall = time.perf_counter() - t0
        d = out / name
        d.mkdir(exist_ok=True)
        write_csv(data, d / "result.csv")
        for p in sc.plots:
            PLOTS[p](data, f"{name}: {sc.description[:70]}", d / f"{p}.png")
        print(f"{name}: {sc.stop_time:g} s simulated in {wall:.2f} s wall -> {d}")
        if sc.closed_loop:
            table[name] = closed_loop_metrics(data, z_ref=sc.z_target)
        if sc.bottom:
            bottom[name] = bottom_metrics(data, window_x=sc.window_x, window_t=sc.window_t)
    if bottom:
        md = bottom_table(bottom)
        (out / "bottom-metrics.md").write_text(md)
        print()
        print(md)
    if table:
        md = markdown_table(table)
        (out / "metrics.md").write_text(md)
        keys = list(next(iter(table.values())))
        lines = ["scenario," + ",".join(keys)]
        lines += [n + "," + ",".join(repr(m[k]) for k in keys) for n, m in table.items()]
        (out / "metrics.csv").write_text("\n".join(lines) + "\n")
        print()
        print(md)


def export(dist: Path, out: Path) -> list[Path]:
    """The documented command behind `python -m auvsim export`."""
    from .structure import build_baseline, build_third_party, write_container, write_osp, write_ssp
    from .scenarios import CONTAINER_INPUTS, CONTAINER_OUTPUTS, SSP_PARAMETER_SETS
    from .scenarios import SCENARIOS as S
    system = S["nominal"].build(dist)
    ssp = write_ssp(system, out / "AuvClosedLoop.ssp", "AuvClosedLoop", SSP_PARAMETER_SETS, 90.0,
                    0.01)
    osp = write_osp(system, out / "osp", SSP_PARAMETER_SETS["nominal"], 0.01, 90.0)
    container = write_container(system, out / "AuvClosedLoop.fmu", CONTAINER_INPUTS,
                                CONTAINER_OUTPUTS, 0.01)
    vehicle = build_third_party(out / "thirdparty")
    baseline = build_baseline(out / "baseline")
    from .scenarios import VEHICLE_SSP_PARAMETER_SETS
    four = S["vehicle-realistic"].build(dist)
    vehicle_ssp = write_ssp(four, out / "AuvVehicle.ssp", "AuvVehicle",
                            VEHICLE_SSP_PARAMETER_SETS, 90.0, 0.01)
    vehicle_osp = write_osp(four, out / "osp-vehicle", VEHICLE_SSP_PARAMETER_SETS["realistic"],
                            0.01, 90.0)
    from .scenarios import BOTTOM_SSP_PARAMETER_SETS, bottom_file_system
    six = bottom_file_system(dist)
    bottom_ssp = write_ssp(six, out / "AuvBottomFollower.ssp", "AuvBottomFollower",
                           BOTTOM_SSP_PARAMETER_SETS, 90.0, 0.01)
    bottom_osp = write_osp(six, out / "osp-bottom", BOTTOM_SSP_PARAMETER_SETS["flat"], 0.01,
                           90.0)
    from .scenarios import ECHO_SOUNDER_SSP_PARAMETER_SETS, echo_sounder_file_system
    echo = echo_sounder_file_system(dist, out / "thirdparty" / "EchoSounder.fmu")
    echo_ssp = write_ssp(echo, out / "AuvEchoSounderFollower.ssp", "AuvEchoSounderFollower",
                         ECHO_SOUNDER_SSP_PARAMETER_SETS, 110.0, 0.01)
    return [ssp, osp, container, vehicle, baseline, vehicle_ssp, vehicle_osp, bottom_ssp,
            bottom_osp, echo_ssp]


def _resume_and_timeout(p: argparse.ArgumentParser) -> None:
    """The options campaign and seabed-campaign share for long and remote runs."""
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted campaign: the draws OUT/results.jsonl holds "
                        "(written as they arrive) are not run again")
    p.add_argument("--timeout", type=float, default=60.0,
                   help="with --scheduler: seconds to wait for it and for a worker that runs "
                        "this package (default 60); then an error naming the cause")


def main(argv: list[str] | None = None) -> int:
    # `auvsim ...` (the console script of python/pyproject.toml) or
    # `python -m auvsim ...`: the help names the way it was called.
    called = Path(sys.argv[0]).name
    ap = argparse.ArgumentParser(
        prog="auvsim" if called == "auvsim" else "python -m auvsim",
        description="Run the AUV co-simulation scenarios through fmpy using the packaged "
                    "FMUs in dist/ (build them with `cargo xtask package`).")
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("list", help="list the scenarios")
    e = sub.add_parser("export", help="write the closed loop as an SSP archive, an OSP-IS "
                                      "configuration and a container FMU (all from the same "
                                      "system description), the four-FMU vehicle as an SSP "
                                      "archive and an OSP-IS configuration, and build the "
                                      "third-party PythonFMU plant and altimeter")
    e.add_argument("--dist", type=Path, default=ROOT / "dist", help="folder with the .fmu files")
    e.add_argument("--out", type=Path, default=ROOT / "dist",
                   help="where AuvClosedLoop.ssp, osp/, AuvClosedLoop.fmu, AuvVehicle.ssp, "
                        "osp-vehicle/, AuvBottomFollower.ssp, osp-bottom/, "
                        "AuvEchoSounderFollower.ssp, thirdparty/RemusVehicle.fmu and "
                        "thirdparty/EchoSounder.fmu are written")
    d = sub.add_parser("describe", help="print a scenario as the JSON system description "
                                        "the native master reads "
                                        "(target/release/auv-master SYSTEM.json OUT.npy)")
    d.add_argument("scenario", help="scenario name")
    d.add_argument("--stop", type=float, help="stop time [s] (default: the scenario's)")
    d.add_argument("--coupling", choices=("gauss-seidel", "jacobi"), default="gauss-seidel")
    d.add_argument("--record", help="comma-separated fmu.variable to record instead of the "
                                    "scenario's columns")
    d.add_argument("--dist", type=Path, default=ROOT / "dist", help="folder with the .fmu files")
    r = sub.add_parser("run", help="run scenarios, write CSV and PNG plots")
    r.add_argument("scenarios", nargs="*", help="scenario names (default: all)")
    r.add_argument("--dist", type=Path, default=ROOT / "dist", help="folder with the .fmu files")
    r.add_argument("--out", type=Path, default=ROOT / "out", help="output folder")
    b = sub.add_parser("baselines", help="AuvController against the textbook baselines "
                                         "(LQG, LQG with wave states, PID cascade) on the "
                                         "realistic four-FMU vehicle: writes out/baselines/ and "
                                         "the table in docs/controller.md")
    b.add_argument("--seeds", type=int, default=10, help="sensor seeds, nominal plant (default 10)")
    b.add_argument("--robust-seeds", type=int, default=5,
                   help="sensor seeds per model-error plant (default 5)")
    b.add_argument("--campaign", type=int, metavar="N",
                   help="instead: every controller over the first N draws of the realistic "
                        "Monte-Carlo campaign (writes campaign.md and campaign.csv and the "
                        "campaign table of --docs if given; about 8 s per draw on two cores)")
    b.add_argument("--campaign-seed", type=int, default=1,
                   help="the campaign seed of --campaign (default 1)")
    b.add_argument("--workers", type=int, help="worker processes (default: one per core)")
    b.add_argument("--dist", type=Path, default=ROOT / "dist", help="folder with the .fmu files")
    b.add_argument("--out", type=Path, default=ROOT / "out" / "baselines", help="output folder")
    b.add_argument("--docs", type=Path,
                   help="markdown file whose marked table is replaced (default "
                        "docs/controller.md for the nominal table; the campaign table only "
                        "when given)")
    c = sub.add_parser("campaign", help="Monte-Carlo robustness campaign on Dask: N seeded "
                                        "draws of plant parameters (+/-20 %%) and disturbances, "
                                        "CSV, summary, histograms, scatter plot, worst cases")
    c.add_argument("--runs", type=int, default=1000, help="number of draws (default 1000)")
    c.add_argument("--seed", type=int, default=1, help="campaign seed (default 1)")
    c.add_argument("--duration", type=float, default=60.0, help="simulated time per run [s]")
    c.add_argument("--scheduler", help="address of an existing Dask scheduler (default: a "
                                       "local cluster; the workers need only the installed "
                                       "package, docs/cluster.md)")
    _resume_and_timeout(c)
    c.add_argument("--workers", type=int, help="local workers (default: one per core)")
    c.add_argument("--chunk", type=int, default=25, help="draws per Dask task (default 25)")
    c.add_argument("--replay", type=int, metavar="INDEX",
                   help="rerun draw INDEX of the campaign with --seed and print its metrics")
    c.add_argument("--no-progress", action="store_true", help="no progress bar")
    c.add_argument("--realistic", action="store_true",
                   help="the four-FMU vehicle with the default thruster and sensor (a sensor "
                        "seed per draw) and the controller's defaults")
    c.add_argument("--ahrs", action="store_true",
                   help="with --realistic: the controller also uses the sensor's pitch and "
                        "pitch rate (use_attitude_sensor)")
    c.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   type=_real_setting,
                   help="set an AuvController Real parameter in every draw (repeatable), "
                        "e.g. --set model_uncertainty=0.07")
    c.add_argument("--known-model", nargs="?", const="all", metavar="NAMES",
                   help="a diagnostic: the controller's internal vehicle model set to each "
                        "draw's plant (or only the comma-separated AuvPlant parameters "
                        "NAMES), so the runs show what the model error costs")
    c.add_argument("--dist", type=Path, default=ROOT / "dist", help="folder with the .fmu files")
    c.add_argument("--out", type=Path, default=ROOT / "out" / "campaign", help="output folder")
    sb = sub.add_parser("seabed-campaign",
                        help="Monte-Carlo campaign of the six-FMU bottom follower over random "
                             "fractal seabeds (slopes up to 15 deg) with the robustness "
                             "campaign's plant and disturbance draws, on Dask")
    sb.add_argument("--runs", type=int, default=200, help="number of draws (default 200)")
    sb.add_argument("--seed", type=int, default=1, help="campaign seed (default 1)")
    sb.add_argument("--scheduler", help="address of an existing Dask scheduler (default: a "
                                        "local cluster; the workers need only the installed "
                                        "package, docs/cluster.md)")
    _resume_and_timeout(sb)
    sb.add_argument("--workers", type=int, help="local workers (default: one per core)")
    sb.add_argument("--no-progress", action="store_true", help="no progress bar")
    sb.add_argument("--master", choices=("native", "fmpy"), default="native",
                    help="the master that runs the FMUs: native (target/release/auv-master, "
                         "default) or the fmpy one (the same results, several times slower)")
    sb.add_argument("--dist", type=Path, default=ROOT / "dist",
                    help="folder with the .fmu files")
    sb.add_argument("--out", type=Path, default=ROOT / "out" / "seabed-campaign",
                    help="output folder")
    args = ap.parse_args(argv)
    if args.cmd == "seabed-campaign":
        from . import seabed_campaign as sc
        try:
            runs, results, timing = sc.run_campaign(args.runs, args.seed, args.dist, args.out,
                                                  args.workers, args.scheduler,
                                                  progress=not args.no_progress,
                                                  master=args.master, timeout=args.timeout,
                                                  resume=args.resume)
        except RuntimeError as e:
            print(f"seabed-campaign: {e}", file=sys.stderr)
            return 1
        s = sc.write_report(runs, results, args.out, timing["wall_s"],
                            args.scheduler or args.workers or os.cpu_count() or 1)
        print((args.out / "summary.md").read_text())
        print(f"written to {args.out}")
        return 0 if s["failed"] == 0 else 1
    if args.cmd == "baselines":
        from . import baselines
        if args.campaign is not None:
            if args.campaign < 1:
                print("baselines: --campaign N needs N >= 1", file=sys.stderr)
                return 2
            results = baselines.run_campaign_table(args.dist, args.campaign,
                                                   args.campaign_seed, args.workers)
            # A trial with a few draws must not overwrite the documented table.
            print(baselines.write_campaign(results, args.out, args.campaign,
                                           args.campaign_seed, args.docs))
            print(f"written to {args.out}")
            return 0
        results = baselines.run_table(args.dist, args.seeds, args.robust_seeds, args.workers)
        docs = args.docs or ROOT / "docs" / "controller.md"
        print(baselines.write(results, args.out, args.seeds, args.robust_seeds, docs))
        print(f"written to {args.out}")
        return 0
    if args.cmd == "campaign":
        from . import campaign
        if args.replay is not None:
            print(json.dumps(campaign.replay(args.seed, args.replay, args.replay + 1, args.dist,
                                             args.duration, args.realistic, args.ahrs,
                                             dict(args.set), _known(args.known_model)),
                             indent=1))
            return 0
        try:
            draws, results, timing = campaign.run_campaign(
                args.runs, args.seed, args.dist, args.duration, args.scheduler, args.workers,
                args.chunk, progress=not args.no_progress, realistic=args.realistic,
                ahrs=args.ahrs, controller=dict(args.set),
                known_model=_known(args.known_model), timeout=args.timeout,
                out=args.out, resume=args.resume)
        except RuntimeError as e:
            print(f"campaign: {e}", file=sys.stderr)
            return 1
        s = campaign.write_report(draws, results, args.out, args.duration, timing,
                                  args.scheduler or args.workers or os.cpu_count() or 1)
        print((args.out / "summary.md").read_text())
        print(f"written to {args.out}")
        return 0 if s["failed"] == 0 else 1
    if args.cmd == "export":
        for path in export(args.dist, args.out):
            print(path)
        return 0
    if args.cmd == "describe":
        from . import native
        if args.scenario not in SCENARIOS:
            ap.error(f"unknown scenario {args.scenario}; see `python -m auvsim list`")
        scenario = SCENARIOS[args.scenario]
        system = scenario.build(args.dist)
        if args.record:
            system.record = {}
            for item in args.record.split(","):
                fmu, var = item.strip().split(".", 1)
                system.record.setdefault(fmu, []).append(var)
        stop = scenario.stop_time if args.stop is None else args.stop
        print(json.dumps(native.describe(system, stop, scenario.step, args.coupling), indent=1))
        return 0
    if args.cmd == "list":
        for scenario in SCENARIOS.values():
            print(f"{scenario.name:20s} {scenario.stop_time:6g} s  {scenario.description}")
        return 0
    names = args.scenarios or list(SCENARIOS)
    unknown = [n for n in names if n not in SCENARIOS]
    if unknown:
        ap.error(f"unknown scenario(s): {', '.join(unknown)}; see `python -m auvsim list`")
    run(names, args.dist, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
