"""The native twin of the fmpy master: a :class:`~auvsim.scenarios.System`
described as JSON and run by ``target/release/auv-master``
(``crates/auv-bench/src/cosim/``), which makes the same FMI calls in the
same order with the same values as :class:`auvsim.master.CoSimulation` and
returns the same recording, bit for bit (``tests/test_native_master.py``),
at the cost of the FMUs alone.

Signals must be describable (:class:`~auvsim.master.Constant`,
:class:`~auvsim.master.Sine`, :class:`~auvsim.master.Cosine`,
:class:`~auvsim.master.Sampled`); a system with any other signal is refused
with a :class:`NotDescribable` error naming it, and runs only in the fmpy
master. So do PythonFMUs (``dist/thirdparty``, ``dist/baseline``): their
binary needs the Python interpreter of the process that loads it, and
``auv-master`` has none (``unsupported`` says why a system cannot run here).
"""

from __future__ import annotations

import atexit
import json
import os
import shutil
import subprocess
import tempfile
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable

import numpy as np
import numpy.typing as npt

from . import shipment

if TYPE_CHECKING:
    from .scenarios import System

ROOT = Path(__file__).resolve().parents[2]
#: The native master; ``AUV_MASTER`` overrides it.
BINARY = ROOT / "target" / "release" / "auv-master"


class NotDescribable(ValueError):
    """A system the native master cannot run (a signal that is a Python
    function rather than one of the describable signal classes)."""


class NativeError(RuntimeError):
    """``auv-master`` failed; its message names the FMU, the call, the time
    and the FMU's last log messages; ``index`` is the failing system's
    position in a :func:`run_many` (0 for :func:`run`)."""

    def __init__(self, message: str, index: int = 0):
        super().__init__(message)
        self.index = index


def binary() -> Path:
    path = Path(os.environ.get("AUV_MASTER", BINARY))
    if not path.exists():
        raise FileNotFoundError(
            f"{path} is missing: build it with `cargo build --release -p auv-bench --bin "
            "auv-master` (scripts/main.sh and scripts/test.sh do)")
    return path


def unsupported(system: System) -> str | None:
    """Why ``system`` cannot run in the native master (a signal that is a
    Python function, a PythonFMU), or None when it can."""
    from zipfile import ZipFile
    for fmu, sig in (system.signals or {}).items():
        for name, f in sig.items():
            if not hasattr(f, "spec"):
                return f"signal {fmu}.{name} is a Python function"
    for fmu, path in system.fmus.items():
        with ZipFile(path) as z:
            head = z.read("modelDescription.xml")[:2000].decode(errors="replace")
        if 'generationTool="PythonFMU' in head:
            return f"{fmu} ({Path(path).name}) is a PythonFMU"
    return None


def _value(fmu: str, name: str, x: object) -> bool | int | float | str:
    if isinstance(x, (bool, int, float, str)):
        return x
    if isinstance(x, (np.integer, np.floating, np.bool_)):
        return x.item()
    if isinstance(x, Path):
        return str(x)
    raise NotDescribable(f"start value {fmu}.{name} = {x!r} is not a number, bool or string")


def describe(system: System, stop_time: float, step: float, coupling: str = "gauss-seidel",
             start_time: float = 0.0) -> dict[str, Any]:
    """The JSON description ``auv-master`` reads (dict order kept as lists
    of pairs, so that values are set in the fmpy master's order)."""
    signals = []
    for fmu, sig in (system.signals or {}).items():
        specs = []
        for name, f in sig.items():
            if not hasattr(f, "spec"):
                raise NotDescribable(
                    f"signal {fmu}.{name} is a Python function; the native master runs "
                    "Constant, Sine and Cosine signals only")
            specs.append([name, f.spec()])
        signals.append([fmu, specs])
    return {
        "fmus": [[n, str(Path(p).resolve())] for n, p in system.fmus.items()],
        "connections": list(system.connections),
        "order": list(system.order),
        "coupling": coupling,
        "start_values": [[fmu, [[k, _value(fmu, k, v)] for k, v in sv.items()]]
                         for fmu, sv in (system.start_values or {}).items() if sv],
        "signals": signals,
        "record": [[fmu, list(names)] for fmu, names in system.record.items()],
        "start_time": float(start_time),
        "stop_time": float(stop_time),
        "step": float(step),
    }


def run(system: System, stop_time: float, step: float, coupling: str = "gauss-seidel") -> npt.NDArray[Any]:
    """Run ``system`` in ``auv-master``; the recorded structured array, as
    :meth:`auvsim.master.CoSimulation.run` returns it."""
    return run_many([(system, stop_time, step, coupling)])[0]


_CACHE: list[Path] = []
_CACHE_LOCK = threading.Lock()


def process_cache() -> Path:
    """This process's cache of unpacked archives (``auv-master --cache``):
    a temporary folder (under ``shipment.scratch_root``) made on first use and
    removed when the process exits, so that a campaign worker unpacks each
    archive once however many draws it runs (its threads share it)."""
    with _CACHE_LOCK:
        if not _CACHE:
            path = Path(tempfile.mkdtemp(prefix="auv-fmu-cache-", dir=shipment.scratch_root()))
            atexit.register(shutil.rmtree, path, ignore_errors=True)
            _CACHE.append(path)
        return _CACHE[0]


def run_many(runs: Iterable[tuple[System, float, float] | tuple[System, float, float, str]],
             cache: Path | None = None, executable: Path | None = None) -> list[npt.NDArray[Any]]:
    """:func:`run` of each ``(system, stop_time, step[, coupling])`` of
    ``runs`` in one ``auv-master`` process, one after the other, each
    distinct archive unpacked and loaded once for all of them (with
    ``cache``, once for every process given that folder, e.g.
    :func:`process_cache`); the recordings in order. The first failure
    raises :class:`NativeError` with the failing run's ``index`` (the runs
    before it are discarded). ``executable``: this ``auv-master`` instead
    of :func:`binary`'s."""
    runs = list(runs)
    master = binary() if executable is None else executable
    with tempfile.TemporaryDirectory(prefix="auv-master-") as tmp:
        systems, args = [], [] if cache is None else ["--cache", str(cache)]
        for i, spec in enumerate(runs):
            path = Path(tmp) / f"system{i}.json"
            path.write_text(json.dumps(describe(*spec)))
            systems.append(str(path))
            args += [str(path), str(Path(tmp) / f"run{i}.npy")]
        p = subprocess.run([str(master), *args], capture_output=True, text=True, check=False)
        if p.returncode != 0:
            message = p.stderr.strip() or f"auv-master exited with {p.returncode}"
            failing = [i for i, a in enumerate(systems) if f"{a}: " in message]
            index = failing[0] if failing else 0
            raise NativeError(message.replace(f"{systems[index]}: ", "", 1), index)
        return [np.load(Path(tmp) / f"run{i}.npy") for i in range(len(runs))]
