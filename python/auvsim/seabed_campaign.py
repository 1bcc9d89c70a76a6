"""Monte-Carlo campaign of the six-FMU bottom follower over random seabeds
(docs/guidance.md), on Dask.

* Draws: run ``i`` takes the plant parameters, the disturbances and the
  sensor seed of run ``i`` of the robustness campaign (``campaign.draw`` in
  realistic mode: every Table 1 parameter x U(0.8, 1.2), buoyancy +/-1 %,
  disturbances up to twice the paper's), and a seabed of its own from
  ``default_rng(SeedSequence([seed, 14, i]))``: a fractal profile (spectral
  synthesis, amplitude spectrum ~ k^-(H + 1/2) with Hurst exponent H = 0.7,
  wavelengths 8-400 m) of 3 m RMS around 25 m, its slope limited to 15 deg
  (the gradient clipped and integrated again), flat for the first 60 m
  (where the vehicle dives from the surface), as a CSV file of points every
  0.5 m that AuvSonar reads (``seabed_profile = 5``); the sonar's seed is
  ``i + 1``.
* Runs: each draw is one Dask task running the six FMUs (``scenarios._bottom``,
  10 ms, 120 s) through the native master (``auvsim.native``, the fmpy
  master's twin: the same recording, ``--master fmpy`` runs that one) twice, once
  per altimeter configuration of ``ALTIMETERS``: AuvSonar's two beams, and
  its downward beam alone (``use_forward = false``: a single-beam
  altimeter), columns ``sb_*``.
* Metrics (``run_metrics``): the closest approach to the seabed after 5 s
  (the true altitude), the altitude error after 45 s (RMS, max, 99th
  percentile over the run) and its guidance part (true seabed - z_ref - 5)
  and controller part (z - z_ref), the fin std after 40 s, the seabed
  estimate's largest error after 5 s, funnel breaches, the largest
  guidance mode; and the two limits of ``auvsim.follower_limits`` (full
  preview, causal) over the draw's seabed along its two-beam run's path,
  after 45 s, at each of ``LIMIT_BOUNDS``.
* Report (``--out``): runs.csv, seabeds/ (the CSV of every draw, so a run
  can be replayed), summary.md with the fraction of runs that never came
  closer than 1 m and the altitude-error distribution, histograms.png.
"""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np
import numpy.typing as npt

from .campaign import WORKER_TIMEOUT, Journal, disturbances, draw, map_on_dask, write_histograms
from .shipment import Shipment

if TYPE_CHECKING:
    from .scenarios import System

#: The altimeter configurations each draw runs with (AuvGuidance start
#: values): AuvSonar's two beams, and its downward beam alone (a
#: single-beam altimeter with a valid flag).
ALTIMETERS = {"two-beam": {}, "single-beam": {"use_forward": False}}
#: Per-configuration metrics (``sb_`` before the single-beam ones).
RUN_METRICS = ["closest_m", "alt_rms_m", "alt_max_m", "alt_p99_m", "guidance_rms_m",
               "controller_rms_m", "delta_std_deg", "estimate_err_max_m", "breaches", "mode_max"]
#: The reference bounds the limits are computed at (rate m/s, accel m/s^2).
LIMIT_BOUNDS = ((0.8, 0.15), (0.8, 0.3))
LIMIT_METRICS = [f"{kind}_{int(round(a * 100)):03d}_m" for _, a in LIMIT_BOUNDS
                 for kind in ("full", "causal")]
#: Per-run metrics, in CSV order.
METRICS = RUN_METRICS + [f"sb_{m}" for m in RUN_METRICS] + LIMIT_METRICS + ["slope_max_deg"]

SLOPE_MAX = math.radians(15.0)
X0, X1, DX = -50.0, 400.0, 0.5


def fractal_seabed(rng: np.random.Generator, depth: float = 25.0, rms: float = 3.0,
                   hurst: float = 0.7, flat_until: float = 60.0) -> npt.NDArray[np.float64]:
    """Points ``(x, depth)`` of a random seabed (module docstring)."""
    x = np.arange(X0, X1 + DX / 2, DX)
    n = len(x)
    k = np.fft.rfftfreq(n, DX)  # cycles per metre
    amp = np.zeros_like(k)
    band = (k >= 1.0 / 400.0) & (k <= 1.0 / 8.0)
    amp[band] = k[band] ** -(hurst + 0.5)
    spectrum = amp * np.exp(2j * np.pi * rng.uniform(size=len(k)))
    h = np.fft.irfft(spectrum, n)
    h *= rms / max(h.std(), 1e-12)
    # Slope limit: clip the gradient, integrate again, re-centre.
    grad = np.clip(np.diff(h) / DX, -math.tan(SLOPE_MAX), math.tan(SLOPE_MAX))
    h = np.concatenate([[0.0], np.cumsum(grad) * DX])
    h -= h.mean()
    # Flat where the vehicle dives, joined by the slope-limited profile.
    start = np.searchsorted(x, flat_until)
    h = h - h[start]
    h[:start] = 0.0
    return np.column_stack([x, depth - h])


def draws(n: int, seed: int) -> list[dict[str, Any]]:
    """The ``n`` runs: the robustness campaign's realistic draws plus a
    seabed seed each."""
    runs = draw(n, seed, duration=120.0, realistic=True)
    for r in runs:
        r["seabed_seed"] = [seed, 14, r["index"]]
    return runs


def write_seabed(run: Mapping[str, Any], directory: Path) -> Path:
    rng = np.random.default_rng(np.random.SeedSequence(run["seabed_seed"]))
    pts = fractal_seabed(rng)
    path = directory / f"seabed-{run['index']:04d}.csv"
    lines = ["# random seabed of the random-seabed campaign: "
             f"SeedSequence({run['seabed_seed']}), module auvsim.seabed_campaign", "x, depth"]
    lines += [f"{float(x)!r}, {float(d)!r}" for x, d in pts]
    path.write_text("\n".join(lines) + "\n")
    return path


def run_metrics(d: npt.NDArray[Any], after: float = 45.0) -> dict[str, float]:
    """One run's metrics: the closest approach after 5 s, the altitude
    error after ``after`` (RMS, max, 99th percentile) and its guidance and
    controller parts, the fin std after 40 s, the seabed estimate's largest
    error after 5 s, breaches, the largest guidance mode."""
    from .metrics import fin_std, reference_parts, seabed_estimate_error
    t, a = d["time"], d["sonar.altitude_true"]
    err = a[t >= after] - 5.0
    guidance_rms, controller_rms = reference_parts(d, after)
    return {"closest_m": float(a[t >= 5.0].min()),
            "alt_rms_m": float(np.sqrt(np.mean(err ** 2))),
            "alt_max_m": float(np.abs(err).max()),
            "alt_p99_m": float(np.percentile(np.abs(err), 99)),
            "guidance_rms_m": guidance_rms,
            "controller_rms_m": controller_rms,
            "delta_std_deg": float(np.degrees(fin_std(t, d["controller.delta"]))),
            "estimate_err_max_m": seabed_estimate_error(d),
            "breaches": int(d["controller.funnel_breaches"][-1]),
            "mode_max": int(d["guidance.mode"][t >= 1.0].max())}


def draw_systems(run: Mapping[str, Any], dist: Path, seabed_file: Path,
                 altimeters: Mapping[str, Mapping[str, Any]] | None = None) -> list[System]:
    """The six-FMU systems of draw ``run`` over its seabed file, one per
    altimeter configuration (AuvGuidance start values; default
    ``ALTIMETERS``): the draw's plant, disturbances and sensor seed, the
    sonar's seed ``index + 1``."""
    from .scenarios import _bottom
    systems = []
    for guidance in (ALTIMETERS if altimeters is None else altimeters).values():
        system = _bottom({"seabed_profile": 5, "seabed_file": str(seabed_file),
                          "seed": run["index"] + 1}, guidance=guidance, controller=None)(dist)
        system.start_values["plant"].update(run["plant"])
        system.start_values["sensor"]["seed"] = run["sensor_seed"]
        system.signals["plant"] = disturbances(run)
        systems.append(system)
    return systems


#: The archives of the six-FMU vehicle (``scenarios._bottom``).
VEHICLE_FMUS = ("AuvSonar.fmu", "AuvGuidance.fmu", "AuvController.fmu", "AuvThruster.fmu",
                "AuvPlant.fmu", "AuvDepthSensor.fmu")


def vehicle_shipment(dist: Path, master: str = "native") -> Shipment:
    """What a draw needs on a worker (``auvsim.shipment``): the six archives
    of ``dist`` and, for the native master, ``auv-master``."""
    from . import native
    files = {name: dist / name for name in VEHICLE_FMUS}
    if master == "native":
        files["auv-master"] = native.binary()
    return Shipment.of(files, executables=[n for n in files if n == "auv-master"])


def run_shipped(run: Mapping[str, Any], shipment: Shipment, master: str = "native") -> dict[str, Any]:
    """:func:`run_one` from the files of ``shipment`` unpacked on this
    worker, the seabed file written into a folder of the task's own beside
    them and removed with it (a Dask task: no path of the client)."""
    folder = shipment.unpack()
    binary = folder / "auv-master" if master == "native" else None
    with tempfile.TemporaryDirectory(prefix="seabed-", dir=folder) as seabeds:
        return run_one(run, str(folder), seabeds, master, binary)


def run_one(run: Mapping[str, Any], dist: str, seabeds: str, master: str = "native",
            binary: Path | None = None) -> dict[str, Any]:
    """One draw through the six FMUs (a Dask task) in ``master`` (the native
    master of ``auvsim.native`` by default, or the fmpy one: the same
    recording), once with each altimeter configuration, and the two limits of its seabed along its
    two-beam run's path (``auvsim.follower_limits``) at ``LIMIT_BOUNDS``."""
    from . import native
    from .follower_limits import causal_limits, full_preview_limit, track_from_run
    file = write_seabed(run, Path(seabeds))
    out: dict[str, Any] = {"index": run["index"], "failed": None}
    systems = draw_systems(run, Path(dist), file)

    def failed(i: int, e: Exception) -> dict[str, Any]:  # a failed run is a result: reported, not hidden
        return {"index": run["index"],
                "failed": f"{list(ALTIMETERS)[i]}: " + " | ".join(str(e).split("\n"))}

    if master == "native":
        # Both configurations in one auv-master process, the archives
        # unpacked once per worker process (its cache).
        try:
            recordings = native.run_many([(s, run["duration"], 0.01) for s in systems],
                                         cache=native.process_cache(),
                                         executable=binary)
        except Exception as e:
            return failed(getattr(e, "index", 0), e)
    else:
        recordings = []
        for i, system in enumerate(systems):
            try:
                recordings.append(system.run(run["duration"], 0.01, master=master))
            except Exception as e:
                return failed(i, e)
    for prefix, d in zip(("", "sb_"), recordings):
        out.update({prefix + k: v for k, v in run_metrics(d).items()})
    track = track_from_run(recordings[0])
    causal_rows = causal_limits(track, 45.0, bounds=LIMIT_BOUNDS)
    for (vm, am), full, causal, row in zip(LIMIT_BOUNDS, LIMIT_METRICS[::2], LIMIT_METRICS[1::2],
                                           causal_rows):
        out[full] = full_preview_limit(track, 45.0, rate_max=vm, accel_max=am).rms
        out[causal] = row.rms
    pts = np.loadtxt(file, delimiter=",", comments="#", skiprows=2)
    out["slope_max_deg"] = float(np.degrees(np.arctan(np.abs(np.diff(pts[:, 1])
                                                             / np.diff(pts[:, 0]))).max()))
    return out


def failed_draw(run: Mapping[str, Any], error: str) -> dict[str, Any]:
    """The result of a draw whose task failed (``map_on_dask``'s ``failed``)."""
    return {"index": run["index"], "failed": error}


def run_campaign(n: int, seed: int, dist: Path, out: Path, workers: int | None = None,
                 scheduler: str | None = None, progress: bool = True, master: str = "native",
                 timeout: float = WORKER_TIMEOUT, resume: bool = False
                 ) -> tuple[list[dict[str, Any]], list[dict[str, Any]], dict[str, float]]:
    """Run on Dask (a local cluster, one worker process per core, unless a
    scheduler address is given; the tasks carry the archives and
    ``auv-master`` as a :class:`~auvsim.shipment.Shipment` and write each
    draw's seabed file on the worker, while the report's copies go to
    ``out/seabeds``); returns the draws, the results sorted by index and
    the timing of ``campaign.map_on_dask``. The results are
    journalled in ``out`` as they arrive (``campaign.Journal``); with
    ``resume`` the draws a journal of the same campaign holds are not run
    again."""
    runs = draws(n, seed)
    shipment = vehicle_shipment(dist, master)
    # The report's copy of every draw's seabed (the workers write their own).
    seabeds = out / "seabeds"
    seabeds.mkdir(parents=True, exist_ok=True)
    for run in runs:
        write_seabed(run, seabeds)
    journal = Journal(out, {"kind": "seabed-campaign", "n": n, "seed": seed, "master": master,
                       "build": shipment.key},
                      resume)
    todo = [r for r in runs if r["index"] not in journal.done]
    try:
        new, timing = map_on_dask(run_shipped, todo, scheduler, workers, progress, timeout,
                                  failed_draw, lambda r: journal.add([r]),
                                  shipment=shipment, master=master)
    finally:
        journal.close()
    results = list(journal.done.values()) + new
    results.sort(key=lambda r: r["index"])
    timing["resumed"] = len(journal.done)
    return runs, results, timing


def summary(results: list[dict[str, Any]]) -> dict[str, float]:
    ok = [r for r in results if r.get("failed") is None]
    n = len(results)
    arr = {m: np.array([r[m] for r in ok], dtype=float) for m in METRICS}
    s: dict[str, float] = {"runs": n, "failed": n - len(ok)}
    if ok:
        s.update({
            "never_closer_than_1m_fraction": float(np.mean(arr["closest_m"] >= 1.0)),
            "never_closer_than_2m_fraction": float(np.mean(arr["closest_m"] >= 2.0)),
            "no_breach_fraction": float(np.mean(arr["breaches"] == 0)),
            "climbed_fraction": float(np.mean(arr["mode_max"] == 2)),
        })
        s["sb_never_closer_than_2m_fraction"] = float(np.mean(arr["sb_closest_m"] >= 2.0))
        s["sb_no_breach_fraction"] = float(np.mean(arr["sb_breaches"] == 0))
        for m in METRICS:
            if m.endswith("breaches") or m.endswith("mode_max"):
                continue
            s[f"{m}_min"] = float(arr[m].min())
            s[f"{m}_median"] = float(np.median(arr[m]))
            s[f"{m}_p95"] = float(np.percentile(arr[m], 95))
            s[f"{m}_max"] = float(arr[m].max())
        for a in ("015", "030"):
            s[f"median_rms_over_full_{a}"] = s["alt_rms_m_median"] / s[f"full_{a}_m_median"]
            s[f"sb_median_rms_over_causal_{a}"] = (s["sb_alt_rms_m_median"]
                                                   / s[f"causal_{a}_m_median"])
    return s


def _spread(s: Mapping[str, float], m: str) -> str:
    return f"{s[m + '_min']:.3g} / **{s[m + '_median']:.3g}** / {s[m + '_max']:.3g}"


def write_report(runs: list[dict[str, Any]], results: list[dict[str, Any]], out: Path, wall: float,
                 workers: int | str | None) -> dict[str, float]:
    header = ["index", "seed", "sensor_seed", "z_h_amp", "m_p_amp", "failed", *METRICS]
    lines = [",".join(header)]
    for d, r in zip(runs, results):
        row = [d["index"], d["seed"], d["sensor_seed"], d["z_h"][0], d["m_p"][0],
               json.dumps(r.get("failed") or ""), *[r.get(m, "") for m in METRICS]]
        lines.append(",".join(repr(x) if isinstance(x, float) else str(x) for x in row))
    (out / "runs.csv").write_text("\n".join(lines) + "\n")
    s = summary(results)
    ok = [r for r in results if r.get("failed") is None]
    worst = sorted(ok, key=lambda r: r["closest_m"])[:10]
    md = ["# Bottom-following campaign over random seabeds", "",
          f"{s['runs']} runs of 120 s, seed {runs[0]['seed'] if runs else '-'}, {workers} "
          f"workers, {wall:.1f} s wall. Six FMUs, altitude_ref 5 m, fractal seabeds (slopes up "
          "to 15 deg), the robustness campaign's plant and disturbance draws "
          "(`python/auvsim/seabed_campaign.py`).", "", "| quantity | value |", "|---|---|"]
    md += [f"| {k} | {v:.4g} |" if isinstance(v, float) else f"| {k} | {v} |"
           for k, v in s.items()]
    if ok:
        md += ["", "Medians (min / median / max) beside the limits (after 45 s):", "",
               "| quantity | two-beam | single-beam |", "|---|---|---|"]
        for m, label in (("alt_rms_m", "altitude error RMS [m]"),
                         ("guidance_rms_m", "guidance part RMS [m]"),
                         ("controller_rms_m", "controller part RMS [m]"),
                         ("closest_m", "closest approach [m]"),
                         ("delta_std_deg", "fin std after 40 s [deg]"),
                         ("estimate_err_max_m", "seabed estimate max error [m]")):
            md.append(f"| {label} | {_spread(s, m)} | {_spread(s, 'sb_' + m)} |")
        for m, label in zip(LIMIT_METRICS, ("full-preview limit 0.8 m/s, 0.15 m/s^2 [m]",
                                            "causal limit 0.8 m/s, 0.15 m/s^2 [m]",
                                            "full-preview limit 0.8 m/s, 0.3 m/s^2 [m]",
                                            "causal limit 0.8 m/s, 0.3 m/s^2 [m]")):
            md.append(f"| {label} | {_spread(s, m)} | |")
    md += ["", "Closest approaches (seabed files in `seabeds/`):", "",
           "| index | closest [m] | altitude RMS after 45 s [m] | max [m] | steepest [deg] |",
           "|---|---|---|---|---|"]
    md += [f"| {r['index']} | {r['closest_m']:.2f} | {r['alt_rms_m']:.3f} | "
           f"{r['alt_max_m']:.3f} | {r['slope_max_deg']:.1f} |" for r in worst]
    (out / "summary.md").write_text("\n".join(md) + "\n")
    if ok:
        write_histograms(ok, [("closest_m", "closest approach [m]"),
                              ("alt_rms_m", "altitude error RMS after 45 s [m]"),
                              ("alt_max_m", "max abs altitude error after 45 s [m]")],
                         out / "histograms.png", f"{len(ok)} runs over random seabeds",
                         (1, 3), (12, 3.5), 30)
    return s
