"""What depth reference the vehicle can fly (docs/guidance.md): the rate and
acceleration bounds of AuvGuidance's reference, measured on the closed loop.

AuvGuidance hands the controller ``z_ref``, ``z_ref_dot``, ``z_ref_ddot``
with the acceleration clamped to ``accel_max`` and the rate clamped to
``rate_max`` (docs/guidance.md, item 4): in a large manoeuvre the demanded
acceleration is bang-bang (``+-accel_max`` or 0, jumping at the start, when
the rate reaches its bound, and, for a time-optimal plan, from ``+a`` to
``-a``) and the rate trapezoidal or triangular. This module measures which
pairs ``(rate, accel)`` the closed loop can follow.

**Plant and controller.** The realistic four-FMU vehicle of the bottom
scenarios without sonar and guidance (``scenarios.VEHICLE_LOOP``):
AuvController at its defaults with ``shape_reference = false`` (it tracks the
given reference and derivatives, as in ``scenarios._bottom``), AuvThruster,
AuvPlant and AuvDepthSensor at their defaults, the paper's disturbances
``Z_H = 0.3 sin t``, ``M_P = 0.2 cos 1.5t``, ``u_ref = 2 m/s``, Gauss-Seidel
at 10 ms through the project's native master (``auvsim.native``: the fmpy
master's calls and recording; ``--master fmpy`` runs fmpy). With ``--sensor ideal`` (or
``both``, the default) also the same loop with the sensor ideal and the
controller told so (``ideal_sensors``; the thruster stays realistic).

**Manoeuvre.** The vehicle starts trimmed for level flight at 2 m/s
(``reference.level_trim``; the thruster's shaft at the trim thrust) and holds
its start depth for ``--settle`` = 40 s (the estimator's start-up transient
is over after about 30 s). Then the reference does one depth change with a
trapezoidal rate: acceleration ``a`` until the rate is ``v`` (``v/a`` s),
``--cruise`` s at ``v``, deceleration ``-a`` to rest, hold; the
derivatives are the exact derivatives of ``z_ref``. Two cruise times by
default: 10 s (the acceleration jumps 0 -> a -> 0 -> -a -> 0, each
transient separate, and the cruise shows the error due to the rate alone)
and 0 s (bang-bang: ``+a`` straight to ``-a`` at the peak rate, the
harsher jump of a time-optimal plan). Dives go from 20 m to ``20 + dz`` m,
climbs from ``20 + dz`` m back to 20 m (``dz = v^2/a + v cruise``; the plant
has no depth dependence, so the two fly the same water column and differ
only in direction). Swept over the grid ``a`` x ``v`` (defaults 0.05-1.0
m/s^2 x 0.2-1.5 m/s), climbing and diving, for sensor seeds 1 and 2 (the
ideal sensor: once). Each run is scored over the window from the start of
the manoeuvre to ``--recover`` = 15 s after its end. A hold run (no
manoeuvre, scored over 60 s) gives the noise floor. ``--sine`` adds smooth
checks, ``z_ref = 20 + A (1 - cos(w t))`` for two periods, with peak rate
``A w`` and peak acceleration ``A w^2`` (dive first, then climb).

**Scores per run** (window as above): max and RMS of the true tracking
error ``|z - z_ref|`` (the plant's depth against the reference at the same
instant), the fraction of samples with the fin saturated (``|delta| >= 0.99
delta_max``, ``delta_max`` = 25 deg, the controller's parameter and clamp),
the number of depth-funnel breaches (the controller's ``funnel_breaches``
output, counted over the window; the settle must have none), the closest
approach ``max |e_z| / funnel_z``, the pitch reached (nose up and down), the
largest fin, the largest speed error, the largest true depth rate and the
mean lag behind the reference over the second half of the cruise.

**Criterion.** A run is *flyable* when (1) no funnel breach, (2) the fin is
saturated less than 1 % of the window (``--max-saturation``) and (3) the
tracking error stays within 10 cm (``--max-error``; the hold run's floor
with the realistic sensor is about 4.5 cm). A grid point ``(v, a)`` is
flyable in a direction when every run there (seeds, cruise times) is. A
pair of bounds is usable by the guidance only if *everything below it* is
flyable, since the guidance asks for any rate up to ``rate_max`` with any
acceleration up to ``accel_max``: the summary reports, per rate, the
largest acceleration such that every grid point with no larger rate and
acceleration is flyable (climbing, diving, both), and the same with the
error bound at 20 cm and with none (``--also-error``: fin and funnel
only), since the error bound is a requirement, not a property of the
vehicle.

Outputs (``--out``, default ``out/flyable``): ``runs.csv`` (every run and
its scores, written as the runs finish), ``fmus.json`` (the SHA-256 of the
FMUs, copied from ``--dist`` at the start so that a repackaging during the
sweep cannot mix builds), ``summary.md`` (method, criterion, envelopes, grids, the rows at
0.15 and 0.3 m/s^2, run time, the FMUs' digests). Runs are independent;
``--jobs`` runs them in parallel processes.

    PYTHONPATH=python .venv/bin/python -m auvsim.flyable [--sensor both] [--jobs 2]
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import math
import os
import shutil
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from contextlib import ExitStack
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import numpy as np
import numpy.typing as npt
from fmpy import read_model_description

from . import reference as ref
from .master import Constant, Sampled
from .scenarios import PLANT_STATES, System, _vehicle

ROOT = Path(__file__).resolve().parents[2]

#: The operating point of the issue: 20 m, 2 m/s.
Z_START = 20.0
U_REF = 2.0
STEP = 0.01

DEFAULT_ACCELS = (0.05, 0.075, 0.1, 0.125, 0.15, 0.2, 0.3, 0.5, 1.0)
DEFAULT_RATES = (0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.5)
#: Smooth checks (accel, rate): the present bounds and twice the acceleration.
DEFAULT_SINES = ((0.15, 0.4), (0.15, 0.8), (0.3, 0.4), (0.3, 0.8))

#: What the controller and the sensor are told for each sensor setting.
SENSORS: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {
    "realistic": ({}, {}),
    "ideal": ({"ideal_sensors": True}, {"ideal": True}),
}

CONTROLLER_RECORD = ["delta", "F_P", "e_z", "funnel_z", "funnel_breaches", "theta_hat"]


@dataclass(frozen=True)
class Manoeuvre:
    """A depth-reference manoeuvre starting at ``t0`` from ``z0``.

    ``shape`` is ``"trapezoid"`` (acceleration ``+-accel``, rate up to
    ``rate``, ``cruise`` s at that rate, ``direction`` +1 dive / -1 climb),
    ``"sine"`` (``z0 + direction A (1 - cos w t)`` for ``periods`` periods,
    ``A w = rate``, ``A w^2 = accel``) or ``"hold"`` (no manoeuvre, lasting
    ``cruise`` s)."""
    shape: str
    direction: int
    rate: float
    accel: float
    cruise: float = 10.0
    periods: int = 2
    t0: float = 40.0
    z0: float = Z_START

    @property
    def duration(self) -> float:
        if self.shape == "trapezoid":
            return 2.0 * self.rate / self.accel + self.cruise
        if self.shape == "sine":
            return self.periods * 2.0 * math.pi * self.rate / self.accel
        return self.cruise

    @property
    def depth_change(self) -> float:
        """Depth change of a trapezoid (0 for the others)."""
        if self.shape == "trapezoid":
            return self.rate ** 2 / self.accel + self.rate * self.cruise
        return 0.0

    @property
    def amplitude(self) -> float:
        """``A`` of a sine (the depth change of a trapezoid)."""
        if self.shape == "sine":
            return self.rate ** 2 / self.accel
        return self.depth_change

    def offset(self, tau: float) -> tuple[float, float, float]:
        """Unsigned displacement and its two derivatives ``tau`` s into the
        manoeuvre (0 before it)."""
        if self.shape == "hold" or tau <= 0.0:
            return 0.0, 0.0, 0.0
        v, a = self.rate, self.accel
        if self.shape == "sine":
            w = a / v
            amp = v * v / a
            if tau >= self.duration:
                return 0.0, 0.0, 0.0
            return amp * (1.0 - math.cos(w * tau)), amp * w * math.sin(w * tau), \
                amp * w * w * math.cos(w * tau)
        ta = v / a
        if tau < ta:
            return 0.5 * a * tau * tau, a * tau, a
        s1 = 0.5 * a * ta * ta
        if tau < ta + self.cruise:
            return s1 + v * (tau - ta), v, 0.0
        t3 = tau - ta - self.cruise
        if t3 < ta:
            return s1 + v * self.cruise + v * t3 - 0.5 * a * t3 * t3, v - a * t3, -a
        return 2.0 * s1 + v * self.cruise, 0.0, 0.0

    def reference(self, t: float) -> tuple[float, float, float]:
        """``(z_ref, z_ref_dot, z_ref_ddot)`` at time ``t``."""
        s, s1, s2 = self.offset(t - self.t0)
        d = self.direction
        return self.z0 + d * s, d * s1, d * s2


@dataclass(frozen=True)
class Case:
    """One run: a manoeuvre, a sensor setting and a sensor noise seed."""
    manoeuvre: Manoeuvre
    sensor: str = "realistic"
    seed: int = 1
    recover: float = 15.0

    @property
    def window(self) -> tuple[float, float]:
        m = self.manoeuvre
        return m.t0, m.t0 + m.duration + (self.recover if m.shape != "hold" else 0.0)

    @property
    def stop_time(self) -> float:
        return round(self.window[1] / STEP) * STEP


def _start(path: Path) -> dict[str, float]:
    """Start values of an FMU's Real parameters by name."""
    return {v.name: float(v.start) for v in read_model_description(str(path)).modelVariables
            if v.causality == "parameter" and v.type == "Real" and v.start is not None}


def trim_start(dist: Path, u: float = U_REF) -> tuple[dict[str, float], float]:
    """Plant start values for level flight at ``u`` (the Table 1 defaults of
    ``reference``) and the thruster's shaft speed [rpm] giving the trim
    thrust at ``u``: ``T = rho D^4 (K_T0 n^2 - K_T1 (1 - w_t) u n / D)``."""
    w, theta, _, f_p = ref.level_trim(u, ref.params())
    th = _start(dist / "AuvThruster.fmu")
    rho, d, kt0, kt1, wt = (th[k] for k in ("rho", "D_prop", "K_T0", "K_T1", "wake_fraction"))
    c = f_p / (rho * d ** 4)
    b = kt1 * (1.0 - wt) * u / d
    n = (b + math.sqrt(b * b + 4.0 * kt0 * c)) / (2.0 * kt0)
    return {"u0": u, "w0": w, "q0": 0.0, "theta0": theta}, 60.0 * n


def _component(f: Callable[[float], Any], i: int) -> Callable[[float], float]:
    """``t -> f(t)[i]``."""
    return lambda t: f(t)[i]


def build(case: Case, dist: Path) -> System:
    """The four-FMU vehicle of ``scenarios._vehicle`` with the bottom
    scenarios' controller setting (``shape_reference = false``) and the
    case's reference as input signals."""
    m = case.manoeuvre
    plant, rpm0 = trim_start(dist)
    ctrl, sens = SENSORS[case.sensor]
    system = _vehicle({"thruster": {"rpm0": rpm0}, "sensor": {**sens, "seed": case.seed}},
                      {"shape_reference": False, **ctrl}, {**plant, "z0": m.z0})(dist)
    # The reference tabulated at the communication points (what either
    # master reads of it), so that the run can go to the native master.
    stop = case.stop_time
    system.signals["controller"] = {
        "u_ref": Constant(U_REF),
        **{name: Sampled.of(_component(m.reference, i), 0.0, stop, STEP)
           for i, name in enumerate(("z_ref", "z_ref_dot", "z_ref_ddot"))}}
    system.record = {"plant": PLANT_STATES, "controller": CONTROLLER_RECORD}
    return system


@dataclass
class Result:
    """Scores of one run (over its window; lengths in m, angles in deg)."""
    shape: str
    direction: str
    sensor: str
    seed: int
    rate: float
    accel: float
    cruise: float
    depth_change: float
    duration: float
    max_error: float
    rms_error: float
    saturation: float
    saturated_time: float
    breaches: int
    settle_breaches: int
    closest_approach: float
    pitch_up: float
    pitch_down: float
    max_fin: float
    max_speed_error: float
    max_depth_rate: float
    cruise_offset: float
    cpu: float
    flyable: bool = False
    failed: str = ""


def direction_name(m: Manoeuvre) -> str:
    if m.shape == "hold":
        return "hold"
    if m.shape == "sine":
        return "both"
    return "dive" if m.direction > 0 else "climb"


def score(case: Case, data: npt.NDArray[Any], delta_max: float, max_error: float, max_saturation: float,
          cpu: float) -> Result:
    """The scores of a run and its verdict."""
    m = case.manoeuvre
    t = data["time"]
    t0, t1 = case.window
    win = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    z_ref = np.array([m.reference(x)[0] for x in t[win]])
    err = np.abs(data["plant.z"][win] - z_ref)
    delta = np.abs(data["controller.delta"][win])
    breaches = data["controller.funnel_breaches"]
    before = breaches[t <= t0 + 1e-9]
    theta = np.degrees(data["plant.theta"][win])
    u, w, th = (data[f"plant.{k}"][win] for k in ("u", "w", "theta"))
    z_dot = -u * np.sin(th) + w * np.cos(th)
    cruise_offset = float("nan")
    if m.shape == "trapezoid" and m.cruise > 0.0:
        c0 = m.t0 + m.rate / m.accel + 0.5 * m.cruise
        c1 = m.t0 + m.rate / m.accel + m.cruise
        sel = (t[win] >= c0) & (t[win] <= c1)
        if sel.any():
            # signed along the manoeuvre: > 0 behind the reference
            cruise_offset = float(-m.direction * np.mean((data["plant.z"][win] - z_ref)[sel]))
    approach = np.abs(data["controller.e_z"][win]) / np.maximum(data["controller.funnel_z"][win],
                                                                1e-12)
    r = Result(shape=m.shape, direction=direction_name(m), sensor=case.sensor, seed=case.seed,
               rate=m.rate, accel=m.accel, cruise=m.cruise if m.shape == "trapezoid" else 0.0,
               depth_change=m.amplitude, duration=m.duration,
               max_error=float(err.max()), rms_error=float(np.sqrt(np.mean(err ** 2))),
               saturation=float(np.mean(delta >= 0.99 * delta_max)),
               saturated_time=float(np.sum(delta >= 0.99 * delta_max) * STEP),
               breaches=int(breaches[win][-1] - before[-1]), settle_breaches=int(before[-1]),
               closest_approach=float(approach.max()), pitch_up=float(theta.max()),
               pitch_down=float(theta.min()), max_fin=float(np.degrees(delta.max())),
               max_speed_error=float(np.abs(u - U_REF).max()),
               max_depth_rate=float(np.abs(z_dot).max()), cruise_offset=cruise_offset,
               cpu=cpu)
    r.failed = verdict(r, max_error, max_saturation)
    r.flyable = not r.failed
    return r


def verdict(r: Result, max_error: float, max_saturation: float) -> str:
    """The failed criteria of a run, ``"+"``-joined ("" when flyable)."""
    failed = []
    if r.breaches > 0 or r.settle_breaches > 0:
        failed.append("breach")
    if r.saturation >= max_saturation:
        failed.append("saturation")
    if r.max_error > max_error:
        failed.append("error")
    return "+".join(failed)


def rescored(results: list[Result], max_error: float, max_saturation: float) -> list[Result]:
    """Copies of ``results`` judged with another error bound."""
    out = []
    for r in results:
        failed = verdict(r, max_error, max_saturation)
        out.append(replace(r, failed=failed, flyable=not failed))
    return out


def run_case(args: tuple[Case, str, float, float, str]) -> Result:
    """Build, run (in ``master``: the native master or fmpy, the same
    recording) and score one case (a pool task)."""
    case, dist, max_error, max_saturation, master = args
    dist_path = Path(dist)
    delta_max = _start(dist_path / "AuvController.fmu")["delta_max"]
    c0 = _cpu()
    data = build(case, dist_path).run(case.stop_time, STEP, master=master)
    return score(case, data, delta_max, max_error, max_saturation, _cpu() - c0)


def _cpu() -> float:
    """CPU time of this process and its finished children (the native
    master runs as one) [s]."""
    t = os.times()
    return time.process_time() + t.children_user + t.children_system


def cases(sensors: Sequence[str], accels: Sequence[float], rates: Sequence[float],
          sines: Sequence[tuple[float, float]], seeds: Sequence[int], settle: float,
          cruises: Sequence[float], recover: float) -> list[Case]:
    """Every run of the sweep: per sensor and seed (the ideal sensor has no
    noise: its first seed only), the hold run, the trapezoid grid climbing
    and diving for each cruise time, and the sine checks."""
    out = []
    for sensor in sensors:
        for seed in (seeds if sensor != "ideal" else seeds[:1]):
            out.append(Case(Manoeuvre("hold", 0, 0.0, 0.0, cruise=60.0, t0=settle),
                            sensor, seed, recover))
            for cruise in cruises:
                for a in accels:
                    for v in rates:
                        dz = v * v / a + v * cruise
                        out.append(Case(Manoeuvre("trapezoid", 1, v, a, cruise, t0=settle),
                                        sensor, seed, recover))
                        out.append(Case(Manoeuvre("trapezoid", -1, v, a, cruise, t0=settle,
                                                  z0=Z_START + dz), sensor, seed, recover))
            for a, v in sines:
                out.append(Case(Manoeuvre("sine", 1, v, a, t0=settle), sensor, seed, recover))
    return out


# ----------------------------------------------------------------------------- report

def _grid(results: list[Result], direction: str,
          cruise: float | None = None) -> dict[tuple[float, float], list[Result]]:
    """Trapezoid runs by (accel, rate): one direction, every seed, one
    cruise time or (None) all."""
    g: dict[tuple[float, float], list[Result]] = {}
    for r in results:
        if r.shape == "trapezoid" and r.direction == direction and (
                cruise is None or math.isclose(r.cruise, cruise)):
            g.setdefault((r.accel, r.rate), []).append(r)
    return g


def point_flyable(rs: list[Result]) -> bool:
    return all(r.flyable for r in rs)


def envelope(results: list[Result], directions: Iterable[str], accels: Sequence[float],
             rates: Sequence[float]) -> dict[float, float | None]:
    """Per rate ``v``: the largest grid acceleration ``a`` such that every
    grid point ``(v' <= v, a' <= a)`` is flyable in every given direction
    (None: not even the smallest)."""
    grids = [_grid(results, d) for d in directions]

    def ok(a: float, v: float) -> bool:
        return all(point_flyable(g.get((a, v), [])) and (a, v) in g for g in grids)

    out: dict[float, float | None] = {}
    for v in sorted(rates):
        best = None
        for a in sorted(accels):
            if all(ok(a2, v2) for a2 in accels if a2 <= a for v2 in rates if v2 <= v):
                best = a
            else:
                break
        out[v] = best
    return out


def largest(results: list[Result], direction: str, accels: Sequence[float],
            rates: Sequence[float]) -> tuple[dict[float, float | None], dict[float, float | None]]:
    """Per rate the largest flyable acceleration with every smaller
    acceleration flyable too, and per acceleration the largest flyable rate
    likewise (one direction, one row or column of the grid)."""
    g = _grid(results, direction)

    def longest(values: Sequence[float], ok: Callable[[float], bool]) -> float | None:
        """The largest of the sorted ``values`` up to which every one is ok."""
        best = None
        for x in sorted(values):
            if not ok(x):
                break
            best = x
        return best

    def flyable(a: float, v: float) -> bool:
        return (a, v) in g and point_flyable(g[(a, v)])

    def at_rate(v: float) -> Callable[[float], bool]:
        return lambda a: flyable(a, v)

    def at_accel(a: float) -> Callable[[float], bool]:
        return lambda v: flyable(a, v)

    by_rate = {v: longest(accels, at_rate(v)) for v in sorted(rates)}
    by_accel = {a: longest(rates, at_accel(a)) for a in sorted(accels)}
    return by_rate, by_accel


def _fmt(x: float | None, unit: str = "") -> str:
    return "none" if x is None else f"{x:g}{unit}"


def _worst(rs: list[Result]) -> Result:
    return max(rs, key=lambda r: (not r.flyable, r.max_error))


def grid_table(results: list[Result], direction: str, accels: Sequence[float],
               rates: Sequence[float], cruise: float | None = None) -> list[str]:
    """Markdown matrix: max tracking error [cm] per (accel, rate), with the
    failed criteria (worst run over seeds and, for ``cruise`` None, cruise
    times)."""
    g = _grid(results, direction, cruise)
    lines = ["| a [m/s^2] \\ v [m/s] | " + " | ".join(f"{v:g}" for v in rates) + " |",
             "|---|" + "---|" * len(rates)]
    for a in accels:
        cells = []
        for v in rates:
            rs = g.get((a, v))
            if not rs:
                cells.append("-")
                continue
            w = _worst(rs)
            mark = "ok" if point_flyable(rs) else f"**{w.failed}**"
            cells.append(f"{100 * w.max_error:.1f} {mark}")
        lines.append(f"| {a:g} | " + " | ".join(cells) + " |")
    return lines


COLUMNS = [("direction", "dir", "{}"), ("cruise", "cruise [s]", "{:g}"), ("seed", "seed", "{}"),
           ("rate", "v [m/s]", "{:g}"), ("accel", "a [m/s^2]", "{:g}"),
           ("depth_change", "dz or A [m]", "{:.2f}"), ("max_error", "max err [cm]", "{:.1f}"),
           ("rms_error", "RMS err [cm]", "{:.1f}"), ("saturation", "fin sat [%]", "{:.2f}"),
           ("saturated_time", "fin sat [s]", "{:.2f}"),
           ("breaches", "breaches", "{}"), ("closest_approach", "max e_z/F_z", "{:.2f}"),
           ("pitch_up", "pitch up [deg]", "{:.1f}"), ("pitch_down", "pitch down [deg]", "{:.1f}"),
           ("max_fin", "max fin [deg]", "{:.1f}"), ("max_speed_error", "max abs(u-2) [m/s]",
                                                    "{:.3f}"),
           ("max_depth_rate", "max abs(z') [m/s]", "{:.2f}"),
           ("cruise_offset", "lag at v [cm]", "{:.1f}"), ("failed", "verdict", "{}")]
SCALE = {"max_error": 100.0, "rms_error": 100.0, "saturation": 100.0, "cruise_offset": 100.0}


def rows_table(rs: list[Result]) -> list[str]:
    lines = ["| " + " | ".join(h for _, h, _ in COLUMNS) + " |",
             "|" + "---|" * len(COLUMNS)]
    for r in rs:
        cells = []
        for k, _, f in COLUMNS:
            x = getattr(r, k)
            if k == "failed":
                x = "flyable" if r.flyable else f"not ({r.failed})"
            elif k in SCALE:
                x = SCALE[k] * x
            cells.append(f.format(x))
        lines.append("| " + " | ".join(cells) + " |")
    return lines


#: The archives the runs use.
FMU_NAMES = ("AuvController", "AuvThruster", "AuvPlant", "AuvDepthSensor")


def snapshot(dist: Path, into: Path) -> Path:
    """Copy the FMUs the runs use from ``dist`` into ``into`` (so that a
    repackaging of ``dist`` during a sweep cannot mix builds) and return it."""
    for name in FMU_NAMES:
        shutil.copy2(dist / f"{name}.fmu", into / f"{name}.fmu")
    return into


def fmu_digests(dist: Path) -> dict[str, str]:
    """First 12 hex digits of the SHA-256 of each FMU used."""
    out = {}
    for name in FMU_NAMES:
        path = dist / f"{name}.fmu"
        out[name] = hashlib.sha256(path.read_bytes()).hexdigest()[:12] if path.exists() else "-"
    return out


def envelope_table(rs: list[Result], accels: Sequence[float], rates: Sequence[float]) -> list[str]:
    both = envelope(rs, ["climb", "dive"], accels, rates)
    climb = envelope(rs, ["climb"], accels, rates)
    dive = envelope(rs, ["dive"], accels, rates)
    lines = ["| rate_max v [m/s] | climb: accel_max [m/s^2] | dive: accel_max [m/s^2] "
             "| both: accel_max [m/s^2] |", "|---|---|---|---|"]
    for v in sorted(rates):
        lines.append(f"| {v:g} | {_fmt(climb[v])} | {_fmt(dive[v])} | {_fmt(both[v])} |")
    return lines


def _bound_name(bound: float) -> str:
    return "no error bound (fin and funnel only)" if math.isinf(bound) else \
        f"max error {100 * bound:g} cm"


def headline(rs: list[Result], accels: Sequence[float], rates: Sequence[float],
             at_rate: float, at_accel: float) -> list[str]:
    """The largest flyable bounds per direction, from the envelope."""
    lines = []
    for dirs, name in ((["climb"], "climb"), (["dive"], "dive"), (["climb", "dive"], "both")):
        env = envelope(rs, dirs, accels, rates)
        flown = [v for v, a in env.items() if a is not None]
        v_top = max(flown) if flown else None
        a_top = max((a for a in env.values() if a is not None), default=None)
        v_at = max((v for v, a in env.items() if a is not None and a >= at_accel - 1e-12),
                   default=None)
        lines.append(f"* {name}: largest rate_max {_fmt(v_top, ' m/s')} (with accel_max "
                     f"{_fmt(env[v_top] if v_top is not None else None, ' m/s^2')}); largest "
                     f"accel_max {_fmt(a_top, ' m/s^2')} (with rate_max "
                     f"{_fmt(max((v for v, a in env.items() if a == a_top), default=None), ' m/s')}"
                     f"); at rate_max {at_rate:g} m/s: accel_max "
                     f"{_fmt(env.get(at_rate), ' m/s^2')}; at accel_max {at_accel:g} m/s^2: "
                     f"rate_max {_fmt(v_at, ' m/s')}")
    return lines


def worst_rows(rs: list[Result], accel: float) -> list[Result]:
    """Per (direction, cruise, rate) at ``accel``: the worst seed."""
    groups: dict[tuple[str, float, float], list[Result]] = {}
    for r in rs:
        if r.shape == "trapezoid" and math.isclose(r.accel, accel):
            groups.setdefault((r.direction, -r.cruise, r.rate), []).append(r)
    return [_worst(groups[k]) for k in sorted(groups)]


def read_runs(path: Path) -> list[Result]:
    """The results stored in a ``runs.csv``."""
    kinds = {f.name: f.type for f in fields(Result)}
    out = []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            vals: dict[str, Any] = {}
            for k, x in row.items():
                kind = kinds[k]
                if kind in ("int", int):
                    vals[k] = int(x)
                elif kind in ("float", float):
                    vals[k] = float(x)
                elif kind in ("bool", bool):
                    vals[k] = x == "True"
                else:
                    vals[k] = x
            out.append(Result(**vals))
    return out


def summary(results: list[Result], opts: argparse.Namespace, wall: float | None) -> str:
    accels, rates = opts.accels, opts.rates
    cpu = sum(r.cpu for r in results)
    digests = ", ".join(f"{k} {v}" for k, v in (opts.digests or {}).items()) or "-"
    cruises = ", ".join(f"{c:g}" for c in opts.cruise)
    out = [
        "# Flyable depth reference: rate and acceleration (docs/guidance.md)",
        "",
        "Written by `PYTHONPATH=python .venv/bin/python -m auvsim.flyable` "
        "(method in the module's docstring). The realistic four-FMU vehicle "
        "(AuvController at its defaults with `shape_reference = false`, AuvThruster, "
        "AuvPlant, AuvDepthSensor at their defaults), the paper's disturbances, "
        f"u_ref = 2 m/s, 10 ms, the {opts.master} master; trimmed at the start depth, "
        f"{opts.settle:g} s of hold, then one trapezoidal-rate depth change "
        f"(acceleration +-a to rate v, {cruises} s at v, back to rest at -a; dives "
        "20 m -> 20 m + dz, climbs 20 m + dz -> 20 m), scored from its start to "
        f"{opts.recover:g} s after its end. FMUs (SHA-256): {digests}.",
        "",
        f"**Flyable**: no depth-funnel breach, fin saturated (|delta| >= 0.99 x 25 deg) "
        f"less than {100 * opts.max_saturation:g} % of the window, max |z - z_ref| <= "
        f"{100 * opts.max_error:g} cm (true depth against the reference), for every sensor "
        f"seed ({', '.join(map(str, opts.seeds))}; the ideal sensor: the first) and every "
        f"cruise time ({cruises} s). A pair (rate_max, accel_max) is usable when every "
        "grid point with no larger rate and no larger acceleration is flyable.",
        "",
        f"Runs: {len(results)}, {cpu:.0f} s CPU in the runs, "
        + (f"{wall:.0f} s wall with {opts.jobs} process(es)." if wall is not None else
           "verdicts recomputed from runs.csv (`--rescore`)."),
        "",
        "\"Lag at v\" is the mean depth error over the second half of the cruise, "
        "positive behind the reference: the part of the error due to the rate alone.",
        "",
    ]
    for sensor in opts.sensor_list:
        rs = [r for r in results if r.sensor == sensor]
        if not rs:
            continue
        out += [f"## Sensor: {sensor}", ""]
        holds = [r for r in rs if r.shape == "hold"]
        out += ["Hold (no manoeuvre, scored over the 60 s after the settle): " + "; ".join(
            f"seed {r.seed}: max {100 * r.max_error:.1f} cm, RMS {100 * r.rms_error:.1f} cm, "
            f"fin max {r.max_fin:.1f} deg, max e_z/F_z {r.closest_approach:.2f}, "
            f"{r.breaches} breaches" for r in holds), ""]
        for bound in [opts.max_error] + list(opts.also_error):
            judged = rs if bound == opts.max_error else rescored(rs, bound, opts.max_saturation)
            main_bound = bound == opts.max_error
            out += [f"### Envelope, {_bound_name(bound)}" + ("" if main_bound else
                                                            " (sensitivity)"), ""]
            out += headline(judged, accels, rates, 0.8, 0.15) + [""]
            out += ["Per rate bound v, the largest acceleration bound a such that every grid "
                    "point with rate <= v and acceleration <= a is flyable:", ""]
            out += envelope_table(judged, accels, rates) + [""]
        for cruise in opts.cruise:
            for d in ("climb", "dive"):
                by_rate, by_accel = largest([r for r in rs if math.isclose(r.cruise, cruise)],
                                            d, accels, rates)
                out += [f"### {d}, {cruise:g} s at the peak rate: max |z - z_ref| [cm] and "
                        "verdict (worst seed)", ""]
                out += grid_table(rs, d, accels, rates, cruise)
                out += ["", "Largest flyable acceleration per rate (every smaller one "
                        "flyable): " + ", ".join(f"v {v:g}: {_fmt(a)}"
                                                 for v, a in by_rate.items()),
                        "",
                        "Largest flyable rate per acceleration (every smaller one flyable): "
                        + ", ".join(f"a {a:g}: {_fmt(v)}" for a, v in by_accel.items()), ""]
        for a_pick in (0.15, 0.3):
            pick = worst_rows(rs, a_pick)
            if pick:
                out += [f"### a = {a_pick:g} m/s^2, every rate (worst seed)", ""]
                out += rows_table(pick) + [""]
        sines = [r for r in rs if r.shape == "sine"]
        if sines:
            out += ["### Smooth checks: z_ref = 20 + A (1 - cos wt), two periods "
                    "(peak rate v = A w, peak acceleration a = A w^2)", ""]
            out += rows_table(sorted(sines, key=lambda r: (r.accel, r.rate, r.seed))) + [""]
    out += ["Every run's scores: `runs.csv`.", ""]
    return "\n".join(out)


def _floats(text: str) -> list[float]:
    return [float(x) for x in text.split(",") if x.strip()]


def _pairs(text: str) -> list[tuple[float, float]]:
    """``a:v,a:v`` (empty: none)."""
    out = []
    for item in (x for x in text.split(",") if x.strip()):
        a, _, v = item.partition(":")
        out.append((float(a), float(v)))
    return out


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m auvsim.flyable",
        description="Measure which depth-reference rate and acceleration the closed loop "
                    "(AuvController with shape_reference = false, AuvThruster, AuvPlant, "
                    "AuvDepthSensor, the paper's disturbances, u_ref = 2 m/s) can fly: "
                    "trapezoidal-rate climbs and dives over a grid of peak accelerations and "
                    "rates, scored by funnel breaches, fin saturation and tracking error.")
    p.add_argument("--dist", type=Path, default=ROOT / "dist", help="folder of the FMUs")
    p.add_argument("--out", type=Path, default=ROOT / "out" / "flyable",
                   help="output folder (summary.md, runs.csv)")
    p.add_argument("--sensor", choices=["realistic", "ideal", "both"], default="both",
                   help="depth sensor: AuvDepthSensor at its defaults, ideal, or both")
    p.add_argument("--accels", type=_floats, default=list(DEFAULT_ACCELS),
                   help="peak accelerations [m/s^2], comma-separated")
    p.add_argument("--rates", type=_floats, default=list(DEFAULT_RATES),
                   help="peak rates [m/s], comma-separated")
    p.add_argument("--sine", type=_pairs, default=list(DEFAULT_SINES),
                   help="smooth checks ACCEL:RATE,... ('' for none)")
    p.add_argument("--seeds", type=lambda s: [int(x) for x in s.split(",") if x.strip()],
                   default=[1, 2], help="sensor noise seeds, comma-separated (a point is "
                                        "flyable only if every seed is; the ideal sensor "
                                        "runs the first only)")
    p.add_argument("--settle", type=float, default=40.0, help="hold before the manoeuvre [s]")
    p.add_argument("--cruise", type=_floats, default=[10.0, 0.0],
                   help="times at the peak rate [s], comma-separated (0: bang-bang, the "
                        "acceleration reverses at the peak rate)")
    p.add_argument("--recover", type=float, default=15.0,
                   help="scored time after the manoeuvre ends [s]")
    p.add_argument("--max-error", type=float, default=0.10,
                   help="largest flyable max |z - z_ref| [m]")
    p.add_argument("--also-error", type=_floats, default=[0.2, math.inf],
                   help="further error bounds [m] whose envelopes the summary shows "
                        "('inf': fin and funnel criteria only)")
    p.add_argument("--max-saturation", type=float, default=0.01,
                   help="flyable: fraction of the window with the fin saturated below this")
    p.add_argument("--jobs", type=int, default=1, help="parallel processes")
    p.add_argument("--master", choices=("native", "fmpy"), default="native",
                   help="the master that runs the FMUs: native (target/release/auv-master, "
                        "default) or the fmpy one (the same recording, several times slower)")
    p.add_argument("--rescore", action="store_true",
                   help="run nothing: judge the runs of <out>/runs.csv with the given criteria "
                        "and rewrite <out>/summary.md (grid, seeds and cruise times from the "
                        "file)")
    return p


def main(argv: list[str] | None = None) -> int:
    opts = parser().parse_args(argv)
    opts.sensor_list = ["realistic", "ideal"] if opts.sensor == "both" else [opts.sensor]
    if opts.rescore:
        results: list[Result] = rescored(read_runs(opts.out / "runs.csv"), opts.max_error,
                                         opts.max_saturation)
        traps = [r for r in results if r.shape == "trapezoid"]
        opts.accels = sorted({r.accel for r in traps})
        opts.rates = sorted({r.rate for r in traps})
        opts.cruise = sorted({r.cruise for r in traps}, reverse=True)
        opts.seeds = sorted({r.seed for r in results})
        opts.sensor_list = [k for k in SENSORS if any(r.sensor == k for r in results)]
        meta = opts.out / "fmus.json"
        opts.digests = json.loads(meta.read_text()) if meta.exists() else None
        write_outputs(results, opts, None)
        return 0
    todo = cases(opts.sensor_list, opts.accels, opts.rates, opts.sine, opts.seeds,
                 opts.settle, opts.cruise, opts.recover)
    opts.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="flyable-") as tmp:
        dist = snapshot(opts.dist, Path(tmp))
        opts.digests = fmu_digests(dist)
        (opts.out / "fmus.json").write_text(json.dumps(opts.digests, indent=1) + "\n")
        args = [(c, str(dist), opts.max_error, opts.max_saturation, opts.master) for c in todo]
        w0 = time.perf_counter()
        results = []
        # every run's row as soon as it is done: a sweep cut short keeps its runs
        with open(opts.out / "runs.csv", "w", newline="") as f:
            wr = csv.DictWriter(f, fieldnames=[fl.name for fl in fields(Result)])
            wr.writeheader()
            with ExitStack() as stack:
                if opts.jobs > 1:
                    pool = stack.enter_context(ProcessPoolExecutor(max_workers=opts.jobs))
                    runs: Iterable[Result] = pool.map(run_case, args)
                else:
                    runs = map(run_case, args)
                for i, r in enumerate(runs):
                    results.append(r)
                    wr.writerow(asdict(r))
                    f.flush()
                    _progress(i, len(args), r)
        wall = time.perf_counter() - w0
    write_outputs(results, opts, wall)
    print(f"{len(results)} runs in {wall:.0f} s -> {opts.out / 'summary.md'}")
    return 0


def write_outputs(results: list[Result], opts: argparse.Namespace, wall: float | None) -> None:
    """``runs.csv`` and ``summary.md`` in ``opts.out``."""
    opts.out.mkdir(parents=True, exist_ok=True)
    with open(opts.out / "runs.csv", "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=[fl.name for fl in fields(Result)])
        wr.writeheader()
        for r in results:
            wr.writerow(asdict(r))
    (opts.out / "summary.md").write_text(summary(results, opts, wall))


def _progress(i: int, n: int, r: Result) -> None:
    print(f"[{i + 1}/{n}] {r.sensor} {r.shape} {r.direction} v={r.rate:g} a={r.accel:g} "
          f"seed={r.seed}: max {100 * r.max_error:.1f} cm, sat {100 * r.saturation:.2f} %, "
          f"breaches {r.breaches}, pitch {r.pitch_down:.1f}..{r.pitch_up:.1f} deg -> "
          f"{'flyable' if r.flyable else r.failed} ({r.cpu:.1f} s)", flush=True)


if __name__ == "__main__":
    raise SystemExit(main())
