"""A thin host around fmpy's low-level FMU2Slave for tests: instantiates
with fmpy's own callbacks and logger proxy (which formats messages with
vsnprintf, as in every fmpy simulation) and records every message.

fmpy's logger proxy keeps one Python callback for the whole process (the
last one registered wins), so a single module-level callback routes each
message to the Host that created the instance, by instance name."""

import shutil
from ctypes import byref

from fmpy import extract, read_model_description
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE,
                       fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE)
from fmpy.fmi1 import calloc, free
from fmpy.logging import addLoggerProxy


class Messages(list):
    def texts(self, status=None):
        return [m[2] for m in self if status is None or m[1] == status]

    def has(self, status, *fragments):
        return any(all(f in t for f in fragments) for t in self.texts(status))


_ROUTES: dict[str, "Messages"] = {}
_COUNTER = [0]


def _log(env, name, status, category, message):
    name = name.decode(errors="replace")
    target = _ROUTES.get(name)
    if target is not None:
        target.append((name, status, message.decode(errors="replace"), category.decode()))


CALLBACKS = fmi2CallbackFunctions()
CALLBACKS.logger = fmi2CallbackLoggerTYPE(_log)
CALLBACKS.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
CALLBACKS.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
addLoggerProxy(byref(CALLBACKS))


class Host:
    """Owns an extracted FMU and instances of it."""

    def __init__(self, fmu_path):
        self.path = str(fmu_path)
        self.md = read_model_description(self.path)
        self.unzipdir = extract(self.path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages = Messages()
        self._instances = []
        self.callbacks = CALLBACKS

    def slave(self, name="instance", guid=None, instantiate=True, logging_on=False):
        _COUNTER[0] += 1
        name = f"{name}#{_COUNTER[0]}"
        _ROUTES[name] = self.messages
        fmu = FMU2Slave(guid=guid or self.md.guid, unzipDirectory=self.unzipdir,
                        modelIdentifier=self.md.coSimulation.modelIdentifier,
                        instanceName=name)
        if instantiate:
            fmu.instantiate(callbacks=self.callbacks, loggingOn=logging_on)
        self._instances.append(fmu)
        return fmu

    def close(self):
        shutil.rmtree(self.unzipdir, ignore_errors=True)
