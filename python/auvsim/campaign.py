"""Monte-Carlo robustness campaign on Dask (docs/performance.md).

Draws N plant parameter sets and disturbances from one seed, runs the closed
loop of the packaged AuvPlant and AuvController for each, and reports
fractions, distributions, plots and the worst cases with what replays them.

* Draws: run ``i`` uses ``numpy.random.default_rng(SeedSequence(seed).spawn(N)[i])``,
  so a run depends only on (seed, i), never on how runs are split over
  workers. Every Table 1 parameter is scaled independently by U(0.8, 1.2),
  except the buoyancy: ``B = W (B0/W0)(1 + e)``, e ~ U(-0.01, 0.01), because
  scaling W and B independently by +/-20 % would make the net buoyancy
  +/-120 N against 7 N nominal, more than the fins can hold at 2 m/s (a
  +/-1 % buoyancy error is what a trimmed vehicle has). Disturbances
  Z_H = a1 sin(t + p1), M_P = a2 cos(1.5 t + p2) with a1 ~ U(0, 0.6) N,
  a2 ~ U(0, 0.4) N.m (up to twice the paper's), phases ~ U(0, 2 pi).
* Modes: the two-FMU loop with exact measurements (the paper's setting: the
  controller with ``ideal_sensors``), or ``realistic``: the four-FMU vehicle
  with AuvThruster and AuvDepthSensor at their defaults, a sensor seed per
  draw (``index + 1``) and the controller at its defaults (depth-only, or
  with ``ahrs`` the sensor's pitch and pitch rate: ``use_attitude_sensor``).
* Runs: Dask tasks, each a chunk of draws, executed by ``auv-campaign`` (the
  Rust host in crates/auv-bench, which loads the packaged FMUs with dlopen
  and couples them Gauss-Seidel at 10 ms). A local cluster (one worker
  process per core) unless a scheduler address is given.
* Report (``--out``): runs.csv (every draw and its metrics), summary.md,
  histograms and a scatter plot (PNG), worst.csv (the worst runs with seed
  and index; ``--replay INDEX`` reruns one and writes its metrics).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Mapping, TypeVar

import numpy as np

from . import reference as ref
from .shipment import Shipment

if TYPE_CHECKING:
    from distributed import Client, LocalCluster

    from .master import Signal

_Item = TypeVar("_Item")
_Result = TypeVar("_Result")

ROOT = Path(__file__).resolve().parents[2]
BINARY = ROOT / "target" / "release" / "auv-campaign"

#: Metrics per run, in CSV order.
METRICS = ["z_settle", "overshoot", "final_error", "last_error", "delta_peak_deg",
           "delta_chatter_deg", "F_P_chatter", "fin_std_deg", "breaches", "closest_z",
           "closest_u"]


def draw(n: int, seed: int, duration: float = 60.0, realistic: bool = False,
         ahrs: bool = False, controller: Mapping[str, float] | None = None,
         known_model: bool | list[str] = False) -> list[dict[str, Any]]:
    """The ``n`` runs of a campaign, each a pure function of (seed, index)
    (the plant and disturbance draws do not depend on the mode);
    ``controller`` sets AuvController Real parameters by name in every run;
    ``known_model`` also sets the controller's internal vehicle model to
    each draw's plant (``True``), or only the named parameters of it (a
    diagnostic: what the model error costs)."""
    names = [k for k in ref.TABLE1 if k != "B"]
    known = list(ref.TABLE1) if known_model is True else list(known_model or [])
    unknown = [k for k in known if k not in ref.TABLE1]
    if unknown:
        raise ValueError(f"known_model: no AuvPlant parameter {', '.join(unknown)}")
    runs: list[dict[str, Any]] = []
    for i, child in enumerate(np.random.SeedSequence(seed).spawn(n)):
        rng = np.random.default_rng(child)
        factors = rng.uniform(0.8, 1.2, len(names))
        plant = {k: ref.TABLE1[k] * f for k, f in zip(names, factors)}
        plant["B"] = plant["W"] * ref.TABLE1["B"] / ref.TABLE1["W"] * (1 + rng.uniform(-0.01, 0.01))
        runs.append({
            "index": i, "seed": seed, "duration": duration,
            "plant": {k: float(v) for k, v in plant.items()},
            "z_h": [float(rng.uniform(0.0, 0.6)), float(rng.uniform(0.0, 2 * math.pi))],
            "m_p": [float(rng.uniform(0.0, 0.4)), float(rng.uniform(0.0, 2 * math.pi))],
        })
        if realistic:
            runs[-1].update({"devices": True, "sensor_seed": i + 1,
                             "controller_flags": {"use_attitude_sensor": ahrs}})
        else:
            runs[-1]["controller_flags"] = {"ideal_sensors": True}
        if controller:
            runs[-1]["controller"] = {k: float(v) for k, v in controller.items()}
        if known:
            runs[-1]["known_model"] = True if known_model is True else known
            runs[-1]["controller"] = {**runs[-1].get("controller", {}),
                                      **{k: runs[-1]["plant"][k] for k in known}}
    return runs


def disturbances(run: Mapping[str, Any]) -> dict[str, Signal]:
    """The plant's disturbance signals of draw ``run`` for a Python master:
    ``Z_H = a sin(t + p)``, ``M_P = a cos(1.5 t + p)``, as ``auv-campaign``
    computes them."""
    from .master import Cosine, Sine
    (a, p), (b, q) = run["z_h"], run["m_p"]
    return {"Z_H": Sine(a, 1.0, p), "M_P": Cosine(b, 1.5, q)}


def run_chunk(runs: list[dict[str, Any]], dist: str, binary: str) -> list[dict[str, Any]]:
    """Run a chunk of draws in one ``auv-campaign`` process (a Dask task)."""
    lines = "".join(json.dumps(r) + "\n" for r in runs)
    p = subprocess.run([binary, dist], input=lines, capture_output=True, text=True, check=False)
    if p.returncode != 0:
        raise RuntimeError(f"auv-campaign failed ({p.returncode}): {p.stderr.strip()}")
    return [json.loads(line) for line in p.stdout.splitlines() if line.strip()]


#: The archives ``auv-campaign`` loads from its folder.
HOST_FMUS = ("AuvPlant.fmu", "AuvController.fmu", "AuvThruster.fmu", "AuvDepthSensor.fmu")


def host_shipment(dist: Path, binary: Path | None = None) -> Shipment:
    """What a chunk needs on a worker (``auvsim.shipment``): the four
    archives of ``dist`` ``auv-campaign`` loads and the binary itself."""
    binary = check_binary() if binary is None else binary
    return Shipment.of({**{name: dist / name for name in HOST_FMUS}, "auv-campaign": binary},
                       executables=["auv-campaign"])


def run_shipped_chunk(runs: list[dict[str, Any]], shipment: Shipment) -> list[dict[str, Any]]:
    """:func:`run_chunk` from the files of ``shipment`` unpacked on this
    worker (a Dask task: no path of the client)."""
    folder = shipment.unpack()
    return run_chunk(runs, str(folder), str(folder / "auv-campaign"))


def check_binary(binary: Path = BINARY) -> Path:
    if not binary.exists():
        raise FileNotFoundError(
            f"{binary} is missing: build it with `cargo build --release -p auv-bench --bin "
            "auv-campaign` (scripts/main.sh and scripts/test.sh do)")
    return binary


#: How long a campaign waits for a scheduler to answer and for its first
#: worker that runs this package [s] (``--timeout``).
WORKER_TIMEOUT = 60.0


def worker_identity() -> str:
    """What a Dask worker runs this package as: ``auvsim <version>``."""
    from importlib.metadata import version
    return f"auvsim {version('auvsim')}"


def connect(scheduler: str, timeout: float = WORKER_TIMEOUT) -> Client:
    """A client of the Dask scheduler at ``scheduler`` with at least one
    worker, every worker running this version of the package (checked by
    running :func:`worker_identity` on each); ``RuntimeError`` naming the
    cause otherwise, within about ``timeout`` seconds, never a hang."""
    from dask.distributed import Client
    try:
        client = Client(scheduler, timeout=timeout)
    except (OSError, TimeoutError) as e:
        raise RuntimeError(f"Dask scheduler {scheduler}: no answer within {timeout:g} s "
                           f"({type(e).__name__}: {e})") from None
    try:
        client.wait_for_workers(1, timeout=timeout)
    except TimeoutError:
        client.close()
        raise RuntimeError(f"Dask scheduler {scheduler}: no worker within {timeout:g} s") from None
    # Each worker's answer or its error; a worker that went away meanwhile
    # (its connection closed) is not a verdict on the package.
    from distributed.comm.core import CommClosedError
    seen = client.run(worker_identity, on_error="return")
    gone = (CommClosedError, OSError)
    failed = {w: v for w, v in seen.items()
              if isinstance(v, BaseException) and not isinstance(v, gone)}
    mine = worker_identity()
    other = {w: v for w, v in seen.items() if isinstance(v, str) and v != mine}
    if failed or other or not any(isinstance(v, str) for v in seen.values()):
        client.close()
        if failed:
            errors = "; ".join(f"{w}: {type(e).__name__}: {e}" for w, e in failed.items())
            raise RuntimeError(f"Dask workers of {scheduler} cannot run auvsim ({errors}); "
                               "install the package on them (pip install -e python over "
                               "requirements.txt)")
        if other:
            raise RuntimeError(f"Dask workers of {scheduler} run another package than this "
                               f"client ({mine}): {other}")
        raise RuntimeError(f"Dask scheduler {scheduler}: every worker went away")
    return client


#: Times a Dask task that raised is run again before it counts as failed.
TASK_RETRIES = 2


def failed_chunk(chunk: list[dict[str, Any]], error: str) -> list[dict[str, Any]]:
    """The results of a chunk of draws whose task failed: each draw failed,
    with the error (``map_on_dask``'s ``failed``)."""
    return [{"index": r["index"], "failed": error} for r in chunk]


class Journal:
    """A campaign's results as they arrive: ``results.jsonl`` in its output
    folder, a first line naming the campaign (``identity``), then one JSON
    line per draw, flushed as each task ends. With ``resume`` an existing
    journal of the same campaign is read back (a last line cut short by the
    interruption is dropped) and its draws that did not fail are ``done``;
    a journal of another campaign is an error. Without it the journal
    starts anew."""

    NAME = "results.jsonl"

    def __init__(self, out: Path, identity: dict[str, Any], resume: bool = False) -> None:
        out.mkdir(parents=True, exist_ok=True)
        self.path = out / self.NAME
        head = {"campaign": identity}
        kept: list[dict[str, Any]] = []
        if resume and self.path.exists():
            lines = self.path.read_text().splitlines()
            found = json.loads(lines[0]) if lines else None
            if found != json.loads(json.dumps(head)):
                raise RuntimeError(f"--resume: {self.path} holds another campaign ({found}), "
                                   f"not {head}")
            for line in lines[1:]:
                try:
                    kept.append(json.loads(line))
                except json.JSONDecodeError:
                    break
        self.done: dict[int, dict[str, Any]] = {r["index"]: r for r in kept
                                                if r.get("failed") is None}
        self._file = open(self.path, "w")
        self._file.write(json.dumps(head) + "\n")
        self.add(list(self.done.values()))

    def add(self, results: list[dict[str, Any]]) -> None:
        for r in results:
            self._file.write(json.dumps(r) + "\n")
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def _same(x: Shipment) -> Shipment:
    """A shipment as a task's result (``map_on_dask``)."""
    return x


def map_on_dask(fn: Callable[..., _Result], items: list[_Item], scheduler: str | None,
                workers: int | None, progress: bool, timeout: float = WORKER_TIMEOUT,
                failed: Callable[[_Item, str], _Result] | None = None,
                on_result: Callable[[_Result], object] | None = None,
                **kwargs: Any) -> tuple[list[_Result], dict[str, float]]:
    """``[fn(item, **kwargs) for item in items]`` as Dask tasks, on the
    scheduler at ``scheduler`` (through :func:`connect`, ``timeout``) or a
    local cluster of ``workers`` processes (default one per core); a task
    that raises is run again up to ``TASK_RETRIES`` times, then its result
    is ``failed(item, error text)`` (or, without ``failed``, its exception
    is raised); ``on_result(result)`` is called as each task ends (a
    :class:`Journal`'s ``add``). Returns the results in order and the timing: ``wall_s``
    (everything, cluster start and close included), ``startup_s`` (until the
    client is connected) and ``compute_s`` (from submitting the tasks to
    having every result: the part that parallelises)."""
    from dask.distributed import Client, LocalCluster, as_completed
    t0 = time.perf_counter()
    if not items:
        return [], {"wall_s": 0.0, "startup_s": 0.0, "compute_s": 0.0}
    cluster: LocalCluster | None
    if scheduler:
        client, cluster = connect(scheduler, timeout), None
    else:
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, dashboard_address=None)
        client = Client(cluster)
    t_ready = time.perf_counter()
    try:
        # A shipment is one task of its own that the draws depend on: it goes
        # to each worker once (from the worker that holds it), not with every
        # task, and it is part of the graph, so that the scheduler computes
        # it again if every worker holding it is lost (scattered data would
        # have no lineage: the draws depending on it would be cancelled).
        kwargs = {k: client.submit(_same, v, key=f"shipment-{v.key}")
                  if isinstance(v, Shipment) else v for k, v in kwargs.items()}
        futures = client.map(fn, items, pure=False, retries=TASK_RETRIES, **kwargs)
        position = {f.key: i for i, f in enumerate(futures)}
        results: list[Any] = [None] * len(items)
        for done, future in enumerate(as_completed(futures), 1):
            i = position[future.key]
            try:
                result = future.result()
            except Exception as e:
                if failed is None:
                    raise
                text = " | ".join(f"{type(e).__name__}: {e}".splitlines())
                result = failed(items[i], f"failed {TASK_RETRIES + 1} times: {text}")
            results[i] = result
            if on_result is not None:
                on_result(result)
            if progress:
                print(f"\r{done}/{len(items)} tasks", end="", flush=True)
        if progress:
            print()
        t_done = time.perf_counter()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return results, {"wall_s": time.perf_counter() - t0, "startup_s": t_ready - t0,
                     "compute_s": t_done - t_ready}


def run_campaign(n: int, seed: int, dist: Path, duration: float = 60.0,
                 scheduler: str | None = None, workers: int | None = None,
                 chunk: int = 25, progress: bool = True, realistic: bool = False,
                 ahrs: bool = False, controller: Mapping[str, float] | None = None,
                 known_model: bool | list[str] = False, timeout: float = WORKER_TIMEOUT,
                 out: Path | None = None, resume: bool = False
                 ) -> tuple[list[dict[str, Any]], list[dict[str, Any]], dict[str, float]]:
    """Run a campaign on Dask; returns (draws, results sorted by index,
    timing) with the timing of :func:`map_on_dask`. With ``out`` the
    results are journalled there as they arrive (:class:`Journal`); with
    ``resume`` the draws a journal of the same campaign holds are not run
    again."""
    shipment = host_shipment(dist)
    runs = draw(n, seed, duration, realistic, ahrs, controller, known_model)
    identity = {"kind": "campaign", "n": n, "seed": seed, "duration": duration,
                "realistic": realistic, "ahrs": ahrs, "controller": controller or {},
                "known_model": known_model, "build": shipment.key}
    journal = Journal(out, identity, resume) if out is not None else None
    done = journal.done if journal is not None else {}
    todo = [r for r in runs if r["index"] not in done]
    chunks = [todo[k:k + chunk] for k in range(0, len(todo), chunk)]
    try:
        parts, timing = map_on_dask(run_shipped_chunk, chunks, scheduler, workers, progress,
                                    timeout, failed_chunk, journal.add if journal else None,
                                    shipment=shipment)
    finally:
        if journal is not None:
            journal.close()
    results = list(done.values()) + [r for part in parts for r in part]
    results.sort(key=lambda r: r["index"])
    timing["resumed"] = len(done)
    return runs, results, timing


def settled(r: Mapping[str, Any], duration: float) -> bool:
    """In the 2 % band (0.4 m) of 20 m for the last 10 s and after, with no breach."""
    return r.get("failed") is None and r["z_settle"] <= duration - 10.0


def summary(results: list[dict[str, Any]], duration: float) -> dict[str, float]:
    ok = [r for r in results if r.get("failed") is None]
    arr = {m: np.array([r[m] for r in ok], dtype=float) for m in METRICS}
    n = len(results)
    s = {
        "runs": n,
        "failed": n - len(ok),
        "settled_fraction": sum(settled(r, duration) for r in results) / n if n else math.nan,
        "breach_fraction": float(np.mean(arr["breaches"] > 0)) if ok else math.nan,
        "settled_no_breach_fraction":
            sum(settled(r, duration) and r.get("breaches", 1) == 0 for r in results) / n,
        "no_breach_fraction": float(np.mean(arr["breaches"] == 0)) if ok else math.nan,
        "within_10cm_fraction": float(np.mean(arr["last_error"] <= 0.10)) if ok else math.nan,
        "within_5cm_fraction": float(np.mean(arr["last_error"] <= 0.05)) if ok else math.nan,
    }
    for m in ("z_settle", "overshoot", "last_error", "delta_peak_deg", "delta_chatter_deg",
              "F_P_chatter", "fin_std_deg", "closest_z"):
        if ok:
            s[f"{m}_median"] = float(np.median(arr[m]))
            s[f"{m}_p99"] = float(np.percentile(arr[m], 99))
            s[f"{m}_max"] = float(np.max(arr[m]))
    return s


def write_report(runs: list[dict[str, Any]], results: list[dict[str, Any]], out: Path,
                 duration: float, timing: Mapping[str, float],
                 workers: int | str | None) -> dict[str, Any]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out.mkdir(parents=True, exist_ok=True)
    names = sorted(runs[0]["plant"]) if runs else []
    header = ["index", "seed", "z_h_amp", "z_h_phase", "m_p_amp", "m_p_phase", *names,
              "failed", *METRICS]
    lines = [",".join(header)]
    for draw_, r in zip(runs, results):
        row = [draw_["index"], draw_["seed"], *draw_["z_h"], *draw_["m_p"],
               *[draw_["plant"][k] for k in names], json.dumps(r.get("failed") or ""),
               *[r.get(m, "") for m in METRICS]]
        lines.append(",".join(repr(x) if isinstance(x, float) else str(x) for x in row))
    (out / "runs.csv").write_text("\n".join(lines) + "\n")
    s: dict[str, Any] = summary(results, duration)
    s.update({**timing, "workers": workers, "duration_s": duration})
    ok = [r for r in results if r.get("failed") is None]
    worst = sorted(ok, key=lambda r: -r["last_error"])[:10]
    (out / "worst.csv").write_text("index,seed,last_error,z_settle,breaches,delta_peak_deg\n" + "".join(
        f"{r['index']},{runs[r['index']]['seed']},{r['last_error']!r},{r['z_settle']!r},"
        f"{r['breaches']},{r['delta_peak_deg']!r}\n" for r in worst))
    realistic = bool(runs and runs[0].get("devices"))
    ahrs = bool(runs and runs[0].get("controller_flags", {}).get("use_attitude_sensor"))
    mode = ("realistic four-FMU vehicle (default AuvThruster and AuvDepthSensor, a sensor seed "
            "per draw), controller defaults" + (" with the AHRS" if ahrs else ", depth only")
            if realistic else "two FMUs, exact measurements (ideal_sensors)")
    flags = (" --realistic" + (" --ahrs" if ahrs else "")) if realistic else ""
    known = runs[0].get("known_model") if runs else None
    overrides = {k: v for k, v in (runs[0].get("controller", {}) if runs else {}).items()
                 if not (known and k in runs[0]["plant"])}
    if known is True:
        mode += "; the controller's internal vehicle model set to each draw's plant"
        flags += " --known-model"
    elif known:
        mode += ("; the controller's internal vehicle model given each draw's "
                 + ", ".join(known))
        flags += " --known-model " + ",".join(known)
    if overrides:
        mode += "; controller parameters set: " + ", ".join(
            f"{k} = {v:g}" for k, v in overrides.items())
        flags += "".join(f" --set {k}={v:g}" for k, v in overrides.items())
    md = ["# Monte-Carlo campaign", "", f"Mode: {mode}.", "",
          f"{s['runs']} runs of {duration:g} s, seed {runs[0]['seed'] if runs else '-'}, "
          f"{workers} workers, {timing['wall_s']:.1f} s wall ({timing['startup_s']:.1f} s "
          f"cluster start, {timing['compute_s']:.1f} s computing).", "",
          "| quantity | value |", "|---|---|"]
    md += [f"| {k} | {v:.4g} |" if isinstance(v, float) else f"| {k} | {v} |" for k, v in s.items()]
    md += ["", "Worst runs (largest |z - 20| over the last 10 s); replay with "
           f"`python -m auvsim campaign{flags} --seed SEED --replay INDEX`:", "",
           "| index | seed | last 10 s [m] | settle [s] | breaches |", "|---|---|---|---|---|"]
    md += [f"| {r['index']} | {runs[r['index']]['seed']} | {r['last_error']:.4f} | "
           f"{r['z_settle']:.1f} | {r['breaches']} |" for r in worst]
    (out / "summary.md").write_text("\n".join(md) + "\n")
    if ok:
        write_histograms(ok, [("z_settle", "2 % settling time [s]"),
                              ("overshoot", "depth overshoot [m]"),
                              ("delta_peak_deg", "peak fin angle [deg]"),
                              ("delta_chatter_deg", "fin chatter RMS [deg]")],
                         out / "histograms.png", f"{len(ok)} runs", (2, 2), (10, 7), 40)
        fig, a = plt.subplots(figsize=(7, 5))
        b = np.array([r["breaches"] for r in ok])
        sc = a.scatter([r["z_settle"] for r in ok], [r["delta_peak_deg"] for r in ok],
                       c=[r["last_error"] for r in ok], s=10 + 30 * (b > 0), cmap="viridis")
        fig.colorbar(sc, label="max |z - 20| over the last 10 s [m]")
        a.set_xlabel("2 % settling time [s]")
        a.set_ylabel("peak fin angle [deg]")
        a.grid(True, alpha=0.3)
        fig.tight_layout()
        fig.savefig(out / "scatter.png", dpi=110)
        plt.close(fig)
    return s


def write_histograms(rows: list[dict[str, Any]], panels: list[tuple[str, str]], path: Path,
                     title: str, grid: tuple[int, int], size: tuple[float, float],
                     bins: int) -> None:
    """One histogram per ``(metric, axis label)`` of ``panels`` over ``rows``,
    on a ``grid`` of subplots, saved to ``path``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(*grid, figsize=size)
    for a, (m, label) in zip(np.atleast_1d(ax).flat, panels):
        a.hist([r[m] for r in rows], bins=bins)
        a.set_xlabel(label)
        a.set_ylabel("runs")
        a.grid(True, alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def replay(seed: int, index: int, n: int, dist: Path, duration: float = 60.0,
           realistic: bool = False, ahrs: bool = False,
           controller: Mapping[str, float] | None = None,
           known_model: bool | list[str] = False) -> dict[str, Any]:
    """Rerun draw ``index`` of a campaign of ``n`` draws with ``seed``."""
    runs = draw(n, seed, duration, realistic, ahrs, controller, known_model)
    return run_chunk([runs[index]], str(dist), str(check_binary()))[0]
