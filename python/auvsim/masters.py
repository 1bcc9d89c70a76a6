"""The same :class:`~auvsim.scenarios.System` run by other masters than the
project's fmpy loop: OSP libcosim (``libcosimpy``) and Ecos (``ecospy``).

Both couple Jacobi-style: every FMU reads the outputs of the previous
communication point, then all step. The project's fmpy master runs the same
coupling with ``coupling="jacobi"``, which is what the agreement tests
compare against. Each function returns a NumPy structured array with the
columns of :meth:`System.run` (``time``, ``fmu.variable``), one row per
communication point from ``t = step`` on (these masters initialise inside
their first step, so the row at ``t = 0`` is not observable the same way).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Iterator

import numpy as np
import numpy.typing as npt
from fmpy import read_model_description

if TYPE_CHECKING:
    from .scenarios import System


def _columns(system: System) -> tuple[list[tuple[str, str]], list[tuple[str, type[float]]]]:
    cols = [(n, v) for n, names in system.record.items() for v in names]
    dtype = [("time", float)] + [(f"{n}.{v}", float) for n, v in cols]
    return cols, dtype


def _types(system: System) -> dict[str, dict[str, tuple[int, str]]]:
    """variable name -> (value reference, FMI type) per instance."""
    out = {}
    for name, path in system.fmus.items():
        md = read_model_description(str(path))
        out[name] = {v.name: (v.valueReference, v.type) for v in md.modelVariables}
    return out


def _connections(system: System) -> Iterator[tuple[str, str, str, str]]:
    for spec in system.connections:
        left, right = (x.strip() for x in spec.split("->"))
        a, av = left.split(".", 1)
        b, bv = right.split(".", 1)
        yield a, av, b, bv


def run_libcosim(system: System, stop_time: float, step: float) -> npt.NDArray[Any]:
    """Run with OSP libcosim's fixed-step (Jacobi) algorithm. Start values
    become libcosim initial values; signals are applied before every step
    through an override manipulator."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    types = _types(system)
    step_ns = int(round(step * 1e9))
    ex = CosimExecution.from_step_size(step_size=step_ns)
    index = {}
    for name, path in system.fmus.items():
        index[name] = ex.add_local_slave(CosimLocalSlave(fmu_path=str(path), instance_name=name))
        if index[name] < 0:
            raise RuntimeError(f"libcosim could not load {path}")
    for a, av, b, bv in _connections(system):
        if ex.connect_real_variables(index[a], types[a][av][0], index[b], types[b][bv][0]) != 0:
            raise RuntimeError(f"libcosim refused the connection {a}.{av} -> {b}.{bv}")
    setters = {"Real": ex.real_initial_value, "Integer": ex.integer_initial_value,
               "Boolean": ex.boolean_initial_value}
    convert = {"Real": float, "Integer": int, "Boolean": bool}
    for name, values in system.start_values.items():
        for var, value in values.items():
            vr, kind = types[name][var]
            if not setters[kind](index[name], vr, convert[kind](value)):
                raise RuntimeError(f"libcosim refused the initial value {name}.{var} = {value}")
    for name, sig in system.signals.items():
        for var, f in sig.items():
            ex.real_initial_value(index[name], types[name][var][0], float(f(0.0)))
    manipulator = CosimManipulator.create_override()
    ex.add_manipulator(manipulator)
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)

    cols, dtype = _columns(system)
    n = int(round(stop_time / step))
    data = np.empty(n, dtype=dtype)
    readers = []
    for name, names in system.record.items():
        groups: dict[str, list[tuple[str, int]]] = {}
        for var in names:
            vr, kind = types[name][var]
            groups.setdefault(kind, []).append((var, vr))
        readers.append((name, groups))
    getters = {"Real": observer.last_real_values, "Integer": observer.last_integer_values,
               "Boolean": observer.last_boolean_values}
    for k in range(n):
        t = k * step
        for name, sig in system.signals.items():
            vrs = [types[name][var][0] for var in sig]
            manipulator.slave_real_values(index[name], vrs, [float(f(t)) for f in sig.values()])
        if not ex.step():
            raise RuntimeError(f"libcosim step failed at t = {t}")
        data["time"][k] = (k + 1) * step
        for name, groups in readers:
            for kind, pairs in groups.items():
                values = getters[kind](index[name], [vr for _, vr in pairs])
                for (var, _), x in zip(pairs, values):
                    data[f"{name}.{var}"][k] = float(x)
    ex.stop()
    return data


def run_ecos(system: System, stop_time: float, step: float) -> npt.NDArray[Any]:
    """Run with Ecos (``ecospy``). Start values are passed as a named
    parameter set (the only way Ecos applies them); signals are set before
    every step."""
    from ecospy.EcosSimulation import EcosSimulation
    from ecospy.EcosSimulationStructure import EcosSimulationStructure

    types = _types(system)
    convert = {"Real": float, "Integer": int, "Boolean": bool}
    cols, dtype = _columns(system)
    n = int(round(stop_time / step))
    data = np.empty(n, dtype=dtype)
    with EcosSimulationStructure() as ss:
        for name, path in system.fmus.items():
            ss.add_model(name, str(path))
        for a, av, b, bv in _connections(system):
            ss.make_real_connection(f"{a}::{av}", f"{b}::{bv}")
        params = {f"{name}::{var}": convert[types[name][var][1]](value)
                  for name, values in system.start_values.items() for var, value in values.items()}
        params.update({f"{name}::{var}": float(f(0.0))
                       for name, sig in system.signals.items() for var, f in sig.items()})
        if params:
            ss.add_parameter_set("scenario", params)
        with EcosSimulation(structure=ss, step_size=step) as sim:
            if not sim.init(parameter_set="scenario" if params else None):
                raise RuntimeError("Ecos could not initialise the simulation")
            get = {"Real": sim.get_real, "Integer": sim.get_integer, "Boolean": sim.get_bool}
            for k in range(n):
                t = k * step
                for name, sig in system.signals.items():
                    for var, f in sig.items():
                        sim.set_real(f"{name}::{var}", float(f(t)))
                sim.step()
                data["time"][k] = (k + 1) * step
                for name, var in cols:
                    data[f"{name}.{var}"][k] = float(get[types[name][var][1]](f"{name}::{var}"))
            sim.terminate()
    return data


MASTERS = {"libcosim": run_libcosim, "ecos": run_ecos}
