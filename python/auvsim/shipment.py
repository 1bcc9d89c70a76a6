"""What a campaign's tasks need on a worker, shipped as data.

A Dask worker may not see the client's files (another node, a container,
a mount namespace): a task must not carry a path of the client. A
:class:`Shipment` is the files a draw needs (the FMU archives and the
native host that runs them) as bytes, read once on the client and sent to
each worker once (``campaign.map_on_dask`` makes it a task the draws
depend on, which the scheduler recomputes if it is lost); on the worker
:meth:`Shipment.unpack` writes them, once per worker process and shipment,
into a temporary folder under the worker's local directory that is
removed when the process exits, and the task runs from there. The draw's other inputs (its parameters, its seabed's
generator seed) are already data, and so are the results.

The shipped host is a Linux x86-64 executable built on the client
(``cargo build --release -p auv-bench``): a worker must be a machine it runs
on (the same architecture and a C library at least as new), which is what
the worker's ``auvsim`` package, installed from the same checkout, assumes
too.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import tempfile
import threading
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Iterable

#: Unpacked shipments of this process by key (a process-local cache: the
#: worker process's own folders, removed by ``atexit``).
_UNPACKED: dict[str, Path] = {}
_LOCK = threading.Lock()


def scratch_root() -> str | None:
    """Where this process keeps its temporary folders: a Dask worker's own
    local directory (which Dask removes with the worker, also after a
    crash, at its next start on that machine), else the system's
    temporary directory (None)."""
    try:
        from distributed import get_worker
        return str(get_worker().local_directory)
    except (ImportError, ValueError):
        return None


@dataclass(frozen=True)
class Shipment:
    """Files by name (``AuvPlant.fmu``, ``auv-campaign``, ...) as bytes;
    ``executables`` are the names written with execute permission."""
    files: dict[str, bytes]
    executables: frozenset[str] = field(default_factory=frozenset)

    @classmethod
    def of(cls, paths: dict[str, Path], executables: Iterable[str] = ()) -> Shipment:
        """The files at ``paths`` (name -> path on the client), read now;
        ``FileNotFoundError`` naming the first that is missing."""
        files = {}
        for name, path in paths.items():
            if not Path(path).is_file():
                raise FileNotFoundError(f"{path} is missing (shipped to the workers as {name})")
            files[name] = Path(path).read_bytes()
        missing = set(executables) - set(files)
        if missing:
            raise ValueError(f"executables not among the files: {sorted(missing)}")
        return cls(files, frozenset(executables))

    @cached_property
    def key(self) -> str:
        """SHA-256 over the names, modes and contents: two shipments with
        the same key unpack to the same files (computed once per object: a
        worker holds one scattered copy for all its tasks)."""
        h = hashlib.sha256()
        for name in sorted(self.files):
            h.update(f"{name}\0{name in self.executables}\0{len(self.files[name])}\0".encode())
            h.update(self.files[name])
        return h.hexdigest()

    def unpack(self) -> Path:
        """The folder holding this shipment's files in this process: written
        the first time (into a fresh temporary folder under the worker's
        local directory, removed when the process exits), the same folder
        every later time (the process's threads share it)."""
        key = self.key
        with _LOCK:
            if key not in _UNPACKED:
                _UNPACKED[key] = self._write(key)
            return _UNPACKED[key]

    def _write(self, key: str) -> Path:
        """Write the files into a new temporary folder (executables with
        execute permission) and register its removal at exit."""
        folder = Path(tempfile.mkdtemp(prefix=f"auv-shipment-{key[:12]}-", dir=scratch_root()))
        atexit.register(shutil.rmtree, folder, ignore_errors=True)
        for name, data in self.files.items():
            if Path(name).name != name:
                raise ValueError(f"shipped file name {name!r} is not a plain file name")
            path = folder / name
            path.write_bytes(data)
            if name in self.executables:
                os.chmod(path, 0o755)
        return folder
