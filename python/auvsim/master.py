"""A fixed-step FMI 2.0 Co-Simulation master on top of fmpy.

Every FMU is an :class:`Fmu` (an fmpy ``FMU2Slave`` plus its model
description and a recording logger). A :class:`CoSimulation` couples them
by :class:`Connection` s and steps them with a constant communication step:

* ``coupling="gauss-seidel"`` (default): the FMUs step one after the other in
  the given order; each takes its inputs from the latest outputs, so an FMU
  later in the order sees the outputs its predecessors computed in this step
  (controller first: the plant uses the command computed from the
  measurement at the start of the step);
* ``coupling="jacobi"``: all inputs are taken from the outputs at the start
  of the step, then all FMUs step (what OSP libcosim does).
"""

from __future__ import annotations

import math
import shutil
from ctypes import byref
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

import numpy as np
import numpy.typing as npt
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException, calloc, free
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.logging import addLoggerProxy

STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]


class SimulationError(RuntimeError):
    """An FMI call failed; carries the FMU's log messages."""


# fmpy's logger proxy keeps one Python callback per process (the last one
# registered wins), so one module-level callback routes messages to the Fmu
# that owns the instance name.
_ROUTES: dict[str, list[tuple[str, str, str]]] = {}


def _route(_env: object, instance: bytes, status: int, category: bytes, message: bytes) -> None:
    target = _ROUTES.get(instance.decode(errors="replace"))
    if target is not None:
        target.append((STATUS[status] if 0 <= status < 6 else str(status),
                       category.decode(errors="replace"), message.decode(errors="replace")))


_CALLBACKS = fmi2CallbackFunctions()
_CALLBACKS.logger = fmi2CallbackLoggerTYPE(_route)
_CALLBACKS.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
_CALLBACKS.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
addLoggerProxy(byref(_CALLBACKS))


class Fmu:
    """One instance of an FMU archive, addressed by variable name."""

    def __init__(self, path: str | Path, name: str | None = None, logging_on: bool = False) -> None:
        self.path = str(path)
        self.md = read_model_description(self.path)
        self.name = name or self.md.modelName
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.unzipdir = extract(self.path)
        self.messages: list[tuple[str, str, str]] = []
        _ROUTES[self.name] = self.messages
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                               modelIdentifier=self.md.coSimulation.modelIdentifier,
                               instanceName=self.name)
        self.slave.instantiate(callbacks=_CALLBACKS, loggingOn=logging_on)

    def _vr(self, names: Iterable[str], kind: str) -> list[int]:
        vrs = []
        for n in names:
            v = self.variables.get(n)
            if v is None:
                raise KeyError(f"{self.name} has no variable '{n}'")
            if v.type != kind:
                raise TypeError(f"{self.name}.{n} is {v.type}, not {kind}")
            vrs.append(v.valueReference)
        return vrs

    def set(self, values: Mapping[str, Any]) -> None:
        """Set variables by name (Real, Integer, Boolean or String)."""
        by_kind: dict[str, list[tuple[int, Any]]] = {"Real": [], "Integer": [], "Boolean": [],
                                                     "String": []}
        for n, x in values.items():
            v = self.variables.get(n)
            if v is None:
                raise KeyError(f"{self.name} has no variable '{n}'")
            by_kind[v.type].append((v.valueReference, x))
        self._call(lambda: by_kind["Real"] and self.slave.setReal(
            [a for a, _ in by_kind["Real"]], [float(b) for _, b in by_kind["Real"]]))
        self._call(lambda: by_kind["Integer"] and self.slave.setInteger(
            [a for a, _ in by_kind["Integer"]], [int(b) for _, b in by_kind["Integer"]]))
        self._call(lambda: by_kind["Boolean"] and self.slave.setBoolean(
            [a for a, _ in by_kind["Boolean"]], [bool(b) for _, b in by_kind["Boolean"]]))
        self._call(lambda: by_kind["String"] and self.slave.setString(
            [a for a, _ in by_kind["String"]], [str(b) for _, b in by_kind["String"]]))

    def get_real(self, names: list[str]) -> list[float]:
        values: list[float] = self._call(lambda: self.slave.getReal(self._vr(names, "Real")))
        return values

    def reader(self, names: list[str]) -> Callable[[], list[float]]:
        """A function returning the current values of ``names`` (any base
        type, as floats), with the value references grouped once."""
        groups: dict[str, tuple[list[int], list[int]]] = {}
        for i, n in enumerate(names):
            v = self.variables.get(n)
            if v is None:
                raise KeyError(f"{self.name} has no variable '{n}'")
            idx, vrs = groups.setdefault(v.type, ([], []))
            idx.append(i)
            vrs.append(v.valueReference)
        getters = {"Real": self.slave.getReal, "Integer": self.slave.getInteger,
                   "Boolean": self.slave.getBoolean}

        def read() -> list[float]:
            out = [0.0] * len(names)
            for kind, (idx, vrs) in groups.items():
                for i, x in zip(idx, self._call(lambda kind=kind, vrs=vrs: getters[kind](vrs))):
                    out[i] = float(x)
            return out
        return read

    def _call(self, f: Callable[..., Any]) -> Any:
        try:
            return f()
        except FMICallException as e:
            log = "\n  ".join(f"[{s}] {m}" for s, _, m in self.messages[-5:])
            raise SimulationError(f"{self.name}: {e}\n  {log}") from e

    def close(self) -> None:
        try:
            self.slave.freeInstance()
        finally:
            _ROUTES.pop(self.name, None)
            shutil.rmtree(self.unzipdir, ignore_errors=True)


@dataclass(frozen=True)
class Connection:
    """``dst.dst_var := src.src_var`` at every communication point."""
    src: str
    src_var: str
    dst: str
    dst_var: str

    @staticmethod
    def parse(spec: str) -> "Connection":
        """``"plant.u -> controller.u"``"""
        left, right = (s.strip() for s in spec.split("->"))
        a, av = left.split(".", 1)
        b, bv = right.split(".", 1)
        return Connection(a, av, b, bv)


Signal = Callable[[float], float]


@dataclass(frozen=True)
class Constant:
    """A constant input signal (a :data:`Signal` the native master of
    ``auvsim.native`` can run too, as any of the classes below)."""
    value: float

    def __call__(self, t: float) -> float:
        return self.value

    def spec(self) -> dict[str, Any]:
        return {"kind": "constant", "value": self.value}


@dataclass(frozen=True)
class Sine:
    """``amplitude * sin(omega * t + phase)``."""
    amplitude: float
    omega: float = 1.0
    phase: float = 0.0

    def __call__(self, t: float) -> float:
        return self.amplitude * math.sin(self.omega * t + self.phase)

    def spec(self) -> dict[str, Any]:
        return {"kind": "sine", "amplitude": self.amplitude, "omega": self.omega,
                "phase": self.phase}


@dataclass(frozen=True)
class Sampled:
    """A signal given at the communication points ``start + k step`` only
    (``Sampled.of`` tabulates any function there, so a master that reads it
    at those instants sees the function's own values, bit for bit)."""
    start: float
    step: float
    values: tuple[float, ...]

    @staticmethod
    def of(f: Signal, start: float, stop: float, step: float) -> "Sampled":
        n = int(round((stop - start) / step))
        return Sampled(start, step, tuple(float(f(start + k * step)) for k in range(n + 1)))

    def __call__(self, t: float) -> float:
        k = int(round((t - self.start) / self.step))
        if not 0 <= k < len(self.values) or not math.isclose(
                self.start + k * self.step, t, rel_tol=1e-12, abs_tol=1e-12):
            raise ValueError(f"t = {t} is not one of the {len(self.values)} sampled instants "
                             f"{self.start} + k {self.step}")
        return self.values[k]

    def spec(self) -> dict[str, Any]:
        return {"kind": "samples", "start": self.start, "step": self.step,
                "values": list(self.values)}


@dataclass(frozen=True)
class Cosine:
    """``amplitude * cos(omega * t + phase)``."""
    amplitude: float
    omega: float = 1.0
    phase: float = 0.0

    def __call__(self, t: float) -> float:
        return self.amplitude * math.cos(self.omega * t + self.phase)

    def spec(self) -> dict[str, Any]:
        return {"kind": "cosine", "amplitude": self.amplitude, "omega": self.omega,
                "phase": self.phase}


class CoSimulation:
    """Fixed-step master. ``order`` lists FMU names in stepping order."""

    def __init__(self, fmus: dict[str, Fmu], connections: Iterable[Connection | str],
                 order: list[str] | None = None, coupling: str = "gauss-seidel") -> None:
        if coupling not in ("gauss-seidel", "jacobi"):
            raise ValueError(f"unknown coupling '{coupling}'")
        self.fmus = fmus
        self.connections = [c if isinstance(c, Connection) else Connection.parse(c)
                            for c in connections]
        self.order = order or list(fmus)
        self.coupling = coupling
        #: Output readers by (FMU, variable names), built on first use.
        self._readers: dict[tuple[str, tuple[str, ...]], Callable[[], list[float]]] = {}
        for c in self.connections:
            for fmu, var in ((c.src, c.src_var), (c.dst, c.dst_var)):
                if fmu not in fmus or var not in fmus[fmu].variables:
                    raise KeyError(f"connection {c}: no variable {fmu}.{var}")

    def _inputs_for(self, name: str, latest: dict[tuple[str, str], float]) -> dict[str, float]:
        return {c.dst_var: latest[(c.src, c.src_var)] for c in self.connections if c.dst == name}

    def run(self, stop_time: float, step: float,
            start_values: dict[str, dict[str, Any]] | None = None,
            signals: dict[str, dict[str, Signal]] | None = None,
            record: dict[str, list[str]] | None = None, start_time: float = 0.0
            ) -> npt.NDArray[Any]:
        """Run and return a NumPy structured array with ``time`` and the
        recorded ``fmu.variable`` columns at every communication point."""
        start_values = start_values or {}
        signals = signals or {}
        record = record or {n: [v.name for v in f.md.modelVariables if v.causality == "output"]
                            for n, f in self.fmus.items()}
        sources = sorted({(c.src, c.src_var) for c in self.connections})
        n_steps = int(round((stop_time - start_time) / step))
        if not math.isclose(start_time + n_steps * step, stop_time, rel_tol=1e-12, abs_tol=1e-12):
            raise ValueError("stop_time - start_time must be a multiple of step")

        def drive(name: str, t: float) -> dict[str, float]:
            return {var: f(t) for var, f in signals.get(name, {}).items()}

        for name, fmu in self.fmus.items():
            if start_values.get(name):
                fmu.set(start_values[name])
            fmu._call(lambda fmu=fmu: fmu.slave.setupExperiment(startTime=start_time,
                                                                stopTime=stop_time))
            fmu._call(fmu.slave.enterInitializationMode)
        # Initialisation Mode: outputs depend on parameters and inputs, so
        # propagate connected values until every FMU has seen its sources
        # (one pass per FMU suffices for a loop without algebraic feedthrough).
        latest: dict[tuple[str, str], float] = {}
        for _ in range(len(self.fmus)):
            for name in self.order:
                fmu = self.fmus[name]
                inputs = {c.dst_var: latest[(c.src, c.src_var)] for c in self.connections
                          if c.dst == name and (c.src, c.src_var) in latest}
                inputs.update(drive(name, start_time))
                if inputs:
                    fmu.set(inputs)
                self._refresh(latest, [s for s in sources if s[0] == name])
        for name in self.order:
            self.fmus[name]._call(self.fmus[name].slave.exitInitializationMode)
        self._refresh(latest, sources)

        columns = [(n, v) for n, names in record.items() for v in names]
        data = np.empty(n_steps + 1, dtype=[("time", float)] + [(f"{n}.{v}", float)
                                                              for n, v in columns])

        readers = {n: self.fmus[n].reader(names) for n, names in record.items()}

        def sample(k: int, t: float) -> None:
            data["time"][k] = t
            for n, names in record.items():
                for v, x in zip(names, readers[n]()):
                    data[f"{n}.{v}"][k] = x

        sample(0, start_time)
        for k in range(n_steps):
            t = start_time + k * step
            if self.coupling == "jacobi":
                for name in self.order:
                    self.fmus[name].set({**self._inputs_for(name, latest), **drive(name, t)})
                for name in self.order:
                    fmu = self.fmus[name]
                    fmu._call(lambda fmu=fmu, t=t: fmu.slave.doStep(t, step))
                self._refresh(latest, sources)
            else:
                for name in self.order:
                    fmu = self.fmus[name]
                    fmu.set({**self._inputs_for(name, latest), **drive(name, t)})
                    fmu._call(lambda fmu=fmu, t=t: fmu.slave.doStep(t, step))
                    self._refresh(latest, [s for s in sources if s[0] == name])
            sample(k + 1, start_time + (k + 1) * step)
        for fmu in self.fmus.values():
            fmu._call(fmu.slave.terminate)
        return data

    def _refresh(self, latest: dict[tuple[str, str], float],
                 sources: Iterable[tuple[str, str]]) -> None:
        """Read the connected outputs of ``sources`` (Real, Integer or
        Boolean; a reader per FMU and variable list, built once)."""
        by_fmu: dict[str, list[str]] = {}
        for src, var in sources:
            by_fmu.setdefault(src, []).append(var)
        for src, names in by_fmu.items():
            key = (src, tuple(names))
            if key not in self._readers:
                self._readers[key] = self.fmus[src].reader(names)
            for var, x in zip(names, self._readers[key]()):
                latest[(src, var)] = x

    def close(self) -> None:
        for fmu in self.fmus.values():
            fmu.close()
