"""Named scenarios. Each builds a :class:`~auvsim.master.CoSimulation` from
the packaged FMUs and says what to record and plot."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from . import reference as ref
from .master import CoSimulation, Fmu

PLANT_STATES = ["u", "w", "q", "theta", "z", "x"]


@dataclass
class Setup:
    sim: CoSimulation
    start_values: dict
    signals: dict
    record: dict


@dataclass
class Scenario:
    name: str
    description: str
    stop_time: float
    build: Callable[[Path], Setup]
    plots: list[str] = field(default_factory=list)
    step: float = 0.01


def _trim_2ms():
    w, th, d, fp = ref.level_trim(2.0, ref.params())
    return {"w": w, "theta": th, "delta": d, "F_P": fp}


def _plant_open_loop(fin: Callable[[float], float] | None = None, disturbed: bool = False):
    def build(dist: Path) -> Setup:
        trim = _trim_2ms()
        plant = Fmu(dist / "AuvPlant.fmu", "plant")
        sim = CoSimulation({"plant": plant}, [])
        delta = fin or (lambda t: trim["delta"])
        signals = {"plant": {"F_P": lambda t: trim["F_P"], "delta": delta}}
        if disturbed:
            signals["plant"]["Z_H"] = lambda t: 0.3 * math.sin(t)
            signals["plant"]["M_P"] = lambda t: 0.2 * math.cos(1.5 * t)
        start = {"plant": {"u0": 2.0, "w0": trim["w"], "theta0": trim["theta"], "z0": 20.0}}
        record = {"plant": PLANT_STATES + ["F_P", "delta", "Z_H", "M_P"]}
        return Setup(sim, start, signals, record)
    return build


def _fin_step(t: float) -> float:
    d0 = _TRIM_CACHE.setdefault("delta", _trim_2ms()["delta"])
    return d0 + (math.radians(1.0) if t >= 1.0 else 0.0)


_TRIM_CACHE: dict = {}

SCENARIOS: dict[str, Scenario] = {
    s.name: s for s in [
        Scenario("plant-trim",
                 "AuvPlant alone at the u = 2 m/s level-flight trim (z = 20 m), trim inputs "
                 "held: an exact equilibrium of eq. (1) stays put.",
                 30.0, _plant_open_loop(), ["plant-states"]),
        Scenario("plant-fin-step",
                 "AuvPlant alone from trim, fin angle +1 deg at t = 1 s: the open-loop pitch "
                 "mode (+0.83 1/s) diverges, which is why the vehicle needs a depth controller.",
                 6.0, _plant_open_loop(fin=_fin_step), ["plant-states"]),
        Scenario("plant-disturbed",
                 "AuvPlant alone from trim with the paper's disturbances Z_H = 0.3 sin t, "
                 "M_P = 0.2 cos 1.5t and trim inputs: open-loop drift.",
                 20.0, _plant_open_loop(disturbed=True), ["plant-states"]),
    ]
}
