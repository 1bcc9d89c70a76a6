"""Child side of tests/test_bad_inputs.py: runs ONE bad-input case against
one FMU in this process, so that a crash kills only this process.

    python bad_input_child.py CASE[:ARG] UNZIPDIR MODEL_ID GUID OTHER_UNZIPDIR OTHER_ID OTHER_GUID

Both FMUs are loaded through fmpy (fmpy.fmi2.FMU2Slave on directories made
by fmpy.extract); their C functions are then called raw, through ctypes
prototypes with explicit argtypes on FMU2Slave.dll, so that NULL, garbage
pointers and huge sizes reach the FMU exactly as written. "Other" is the
other FMU of the project, the source of foreign instances, states and blobs.

Before each call a line "call <label>" goes to stderr (flushed): when the
process dies, the last such line names the call that killed it. At the end
one JSON object goes to stdout:

    {"results": {label: value, ...}, "log": [[instance, status, category, message], ...]}

value is the fmi2Status returned, "NULL"/"instance" for fmi2Instantiate,
null for fmi2FreeInstance, true/false for checks made here. "log" holds
every message the FMU passed to its logger, formatted by fmpy's logger proxy
(vsnprintf, as in every fmpy simulation), decoded as UTF-8 with
backslashreplace (so the bytes ff fe read as the text \\xff\\xfe).

Importing this module has no side effects (the parent imports it for the
function lists); the logger is installed by main().
"""

import json
import random
import sys
from ctypes import (CFUNCTYPE, POINTER, addressof, byref, c_char, c_char_p, c_double, c_int,
                    c_size_t, c_uint, c_void_p, create_string_buffer, sizeof)

from fmpy.fmi1 import calloc, free
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.logging import addLoggerProxy

OK, WARNING, DISCARD, ERROR, FATAL = range(5)
CO_SIMULATION = 1
DO_STEP_STATUS, PENDING_STATUS, LAST_SUCCESSFUL_TIME, TERMINATED = range(4)
SIZE_MAX = 2**64 - 1
ISIZE_MAX = 2**63 - 1
#: Lengths whose byte size overflows for every element type (>= 2 bytes).
OVERFLOWING = (2**62, SIZE_MAX)
#: A length below every size check that no allocation can satisfy
#: (2**58 pointers = 2 EiB).
UNALLOCATABLE = 2**58
#: Not a value reference of any variable of these FMUs.
UNKNOWN_VR = 0xFFFFFFFF

C = c_void_p                  # fmi2Component: a plain address, so any integer goes through
VRS, REALS, INTS = POINTER(c_uint), POINTER(c_double), POINTER(c_int)
STRS, BYTES, STATE_P = POINTER(c_char_p), POINTER(c_char), POINTER(c_void_p)

#: The 34 exported functions: name -> (restype, argtypes), as fmi2FunctionTypes.h.
PROTOTYPES = {
    "fmi2GetTypesPlatform": (c_char_p, []),
    "fmi2GetVersion": (c_char_p, []),
    "fmi2SetDebugLogging": (c_int, [C, c_int, c_size_t, STRS]),
    "fmi2Instantiate": (c_void_p, [c_char_p, c_int, c_char_p, c_char_p, c_void_p, c_int, c_int]),
    "fmi2FreeInstance": (None, [C]),
    "fmi2SetupExperiment": (c_int, [C, c_int, c_double, c_double, c_int, c_double]),
    "fmi2EnterInitializationMode": (c_int, [C]),
    "fmi2ExitInitializationMode": (c_int, [C]),
    "fmi2Terminate": (c_int, [C]),
    "fmi2Reset": (c_int, [C]),
    "fmi2GetReal": (c_int, [C, VRS, c_size_t, REALS]),
    "fmi2GetInteger": (c_int, [C, VRS, c_size_t, INTS]),
    "fmi2GetBoolean": (c_int, [C, VRS, c_size_t, INTS]),
    "fmi2GetString": (c_int, [C, VRS, c_size_t, STRS]),
    "fmi2SetReal": (c_int, [C, VRS, c_size_t, REALS]),
    "fmi2SetInteger": (c_int, [C, VRS, c_size_t, INTS]),
    "fmi2SetBoolean": (c_int, [C, VRS, c_size_t, INTS]),
    "fmi2SetString": (c_int, [C, VRS, c_size_t, STRS]),
    "fmi2GetFMUstate": (c_int, [C, STATE_P]),
    "fmi2SetFMUstate": (c_int, [C, c_void_p]),
    "fmi2FreeFMUstate": (c_int, [C, STATE_P]),
    "fmi2SerializedFMUstateSize": (c_int, [C, c_void_p, POINTER(c_size_t)]),
    "fmi2SerializeFMUstate": (c_int, [C, c_void_p, BYTES, c_size_t]),
    "fmi2DeSerializeFMUstate": (c_int, [C, BYTES, c_size_t, STATE_P]),
    "fmi2GetDirectionalDerivative": (c_int, [C, VRS, c_size_t, VRS, c_size_t, REALS, REALS]),
    "fmi2SetRealInputDerivatives": (c_int, [C, VRS, c_size_t, INTS, REALS]),
    "fmi2GetRealOutputDerivatives": (c_int, [C, VRS, c_size_t, INTS, REALS]),
    "fmi2DoStep": (c_int, [C, c_double, c_double, c_int]),
    "fmi2CancelStep": (c_int, [C]),
    "fmi2GetStatus": (c_int, [C, c_int, INTS]),
    "fmi2GetRealStatus": (c_int, [C, c_int, REALS]),
    "fmi2GetIntegerStatus": (c_int, [C, c_int, INTS]),
    "fmi2GetBooleanStatus": (c_int, [C, c_int, INTS]),
    "fmi2GetStringStatus": (c_int, [C, c_int, STRS]),
}
#: The 30 functions that take a component and return a status.
WITH_COMPONENT = [n for n, (restype, args) in PROTOTYPES.items() if args[:1] == [C] and restype]
#: fmi2Get/Set{Real,Integer,Boolean,String}: name -> element type of the value array.
ACCESSORS = {n: args[3]._type_ for n, (_, args) in PROTOTYPES.items()
             if args[1:3] == [VRS, c_size_t] and len(args) == 4}
#: Functions taking a (pointer, length) array, for the length cases.
SIZED = [*ACCESSORS, "fmi2SetDebugLogging", "fmi2DeSerializeFMUstate"]


def size_limit(name):
    """The largest length the FMU's own check (n * element size <= isize::MAX,
    docs/fmi-export.md) lets through for every array of the call."""
    if name in ACCESSORS:
        return ISIZE_MAX // max(sizeof(c_uint), sizeof(ACCESSORS[name]))
    return ISIZE_MAX // {"fmi2SetDebugLogging": sizeof(c_char_p),
                         "fmi2DeSerializeFMUstate": 1}[name]


RESULTS = {}
LOG = []
CALLBACKS = fmi2CallbackFunctions()


def _text(b):
    return None if b is None else b.decode("utf-8", "backslashreplace")


def _log(env, name, status, category, message):
    LOG.append([_text(name), status, _text(category), _text(message)])


def install_logger():
    CALLBACKS.logger = fmi2CallbackLoggerTYPE(_log)
    CALLBACKS.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    CALLBACKS.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(CALLBACKS))   # fmpy's vsnprintf proxy in front of _log


def call(label, fn, *args):
    """Call fn(*args), record its result under label, return it."""
    print("call", label, flush=True, file=sys.stderr)
    result = fn(*args)
    RESULTS[label] = ("NULL" if result is None else "instance") if fn.restype is c_void_p \
        else result
    return result


def record(label, value):
    RESULTS[label] = value


class Fmu:
    """One FMU loaded by fmpy, its raw functions as attributes without the
    fmi2 prefix (fmu.GetReal is fmi2GetReal)."""

    def __init__(self, unzipdir, model_id, guid):
        self.guid = guid.encode()
        self.slave = FMU2Slave(guid=guid, unzipDirectory=unzipdir, modelIdentifier=model_id,
                               instanceName=model_id)
        for name, (restype, argtypes) in PROTOTYPES.items():
            setattr(self, name[4:], CFUNCTYPE(restype, *argtypes)((name, self.slave.dll)))

    def fresh(self, mode="init", name=b"bad", logging_on=0):
        """A new instance in mode 'instantiated', 'init' (Initialization Mode)
        or 'step' (Step Complete at t = 0); setup calls are not recorded."""
        c = self.Instantiate(name, CO_SIMULATION, self.guid, None, addressof(CALLBACKS), 0,
                             logging_on)
        assert c, "fmi2Instantiate failed"
        if mode in ("init", "step"):
            assert self.SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == OK
            assert self.EnterInitializationMode(c) == OK
        if mode == "step":
            assert self.ExitInitializationMode(c) == OK
        return c

    def state_and_blob(self, c=None):
        """A live FMU state (c_void_p) of instance c (default: a new stepping
        one) and its serialized blob."""
        c = c or self.fresh("step")
        state = c_void_p()
        assert self.GetFMUstate(c, byref(state)) == OK
        size = c_size_t()
        assert self.SerializedFMUstateSize(c, state, byref(size)) == OK
        blob = create_string_buffer(size.value)
        assert self.SerializeFMUstate(c, state, blob, size.value) == OK
        return c, state, blob.raw

    def blob_of(self, c):
        """Everything instance c holds, serialized."""
        _, state, blob = self.state_and_blob(c)
        assert self.FreeFMUstate(c, byref(state)) == OK
        return blob


def good_args(name, state, blob):
    """Valid arguments for every parameter but the component (new ctypes
    objects on every call)."""
    vr, real, integer = (c_uint * 1)(0), (c_double * 1)(0.0), (c_int * 1)(0)
    string = (c_char_p * 1)(b"")
    return {
        "fmi2SetDebugLogging": (1, 0, None),
        "fmi2SetupExperiment": (0, 0.0, 0.0, 0, 0.0),
        "fmi2GetReal": (vr, 1, real), "fmi2SetReal": (vr, 1, real),
        "fmi2GetInteger": (vr, 1, integer), "fmi2SetInteger": (vr, 1, integer),
        "fmi2GetBoolean": (vr, 1, integer), "fmi2SetBoolean": (vr, 1, integer),
        "fmi2GetString": (vr, 1, string), "fmi2SetString": (vr, 1, string),
        "fmi2GetFMUstate": (byref(c_void_p()),),
        "fmi2SetFMUstate": (state,),
        "fmi2FreeFMUstate": (byref(c_void_p(state)),),
        "fmi2SerializedFMUstateSize": (state, byref(c_size_t())),
        "fmi2SerializeFMUstate": (state, create_string_buffer(len(blob)), len(blob)),
        "fmi2DeSerializeFMUstate": (create_string_buffer(blob, len(blob)), len(blob),
                                    byref(c_void_p())),
        "fmi2GetDirectionalDerivative": (vr, 1, vr, 1, real, (c_double * 1)()),
        "fmi2SetRealInputDerivatives": (vr, 1, (c_int * 1)(1), real),
        "fmi2GetRealOutputDerivatives": (vr, 1, (c_int * 1)(1), real),
        "fmi2DoStep": (0.0, 0.01, 1),
        "fmi2GetStatus": (DO_STEP_STATUS, integer),
        "fmi2GetRealStatus": (LAST_SUCCESSFUL_TIME, real),
        "fmi2GetIntegerStatus": (DO_STEP_STATUS, integer),
        "fmi2GetBooleanStatus": (TERMINATED, integer),
        "fmi2GetStringStatus": (PENDING_STATUS, string),
    }.get(name, ())


def every_function(fmu, component, donor):
    """Each of the 30 functions with `component` and otherwise valid
    arguments (state and blob from `donor`, a (c, state, blob) of this FMU),
    then fmi2FreeInstance(component)."""
    _, state, blob = donor
    for name in WITH_COMPONENT:
        call(name, getattr(fmu, name[4:]), component, *good_args(name, state.value, blob))
    call("fmi2FreeInstance", fmu.FreeInstance, component)


def foreign_memory(fmu, memory):
    """`memory` (a ctypes buffer larger than an instance) as the component:
    refused, and nothing written into it."""
    before = memory.raw
    every_function(fmu, addressof(memory), fmu.state_and_blob())
    record("memory unchanged", memory.raw == before)


# ---- cases ----------------------------------------------------------------------
# case_x_y is run as "x-y"; each takes (fmu, other[, arg]) and only records:
# the expectations are in the parent.

def case_null_component(fmu, other):
    every_function(fmu, None, fmu.state_and_blob())


def case_zeroed_memory(fmu, other):
    foreign_memory(fmu, create_string_buffer(1 << 16))


def case_random_memory(fmu, other):
    foreign_memory(fmu, create_string_buffer(random.Random(20).randbytes(1 << 16), 1 << 16))


def case_misaligned_component(fmu, other):
    """A live instance's address + 1."""
    c = fmu.fresh("step")
    every_function(fmu, c + 1, fmu.state_and_blob())
    record("instance still works", fmu.DoStep(c, 0.0, 0.01, 1) == OK)


def case_other_fmus_instance(fmu, other):
    """A live instance of the other FMU of the project."""
    c = other.fresh("step")
    before = other.blob_of(c)
    every_function(fmu, c, fmu.state_and_blob())
    record("other instance unchanged", other.blob_of(c) == before)
    record("other instance still works", other.DoStep(c, 0.0, 0.01, 1) == OK)


def case_use_after_free(fmu, other):
    """A freed component; nothing is instantiated after the free, so no new
    instance can take its address (that is the next case)."""
    donor = fmu.state_and_blob()
    c = fmu.fresh("step")
    fmu.FreeInstance(c)
    every_function(fmu, c, donor)   # ends with a second fmi2FreeInstance(c)


def case_use_after_free_address_reused(fmu, other):
    """A freed component whose address the next instance got (the allocator
    hands the same block back): stale and live handle are the same pointer."""
    old = fmu.fresh("step", name=b"old")
    fmu.FreeInstance(old)
    new = fmu.fresh("init", name=b"new")
    record("address reused", old == new)
    call("fmi2GetReal(stale)", fmu.GetReal, old, (c_uint * 1)(0), 1, (c_double * 1)())
    call("fmi2DoStep(stale)", fmu.DoStep, old, 0.0, 0.01, 1)
    fmu.FreeInstance(new)


def case_null_arrays(fmu, other):
    """NULL arrays with n = 1, each call on a new instance in Initialization Mode."""
    for name, elem in ACCESSORS.items():
        fn = getattr(fmu, name[4:])
        call(f"{name}(vr=NULL, n=1)", fn, fmu.fresh(), None, 1, (elem * 1)())
        call(f"{name}(value=NULL, n=1)", fn, fmu.fresh(), (c_uint * 1)(0), 1, None)
    call("fmi2SetDebugLogging(categories=NULL, n=1)", fmu.SetDebugLogging, fmu.fresh(), 1, 1,
         None)
    call("fmi2SetDebugLogging(categories={NULL}, n=1)", fmu.SetDebugLogging, fmu.fresh(), 1, 1,
         (c_char_p * 1)(None))


def case_zero_length_null_arrays(fmu, other):
    c = fmu.fresh()
    for name in ACCESSORS:
        call(f"{name}(NULL, 0, NULL)", getattr(fmu, name[4:]), c, None, 0, None)
    call("fmi2SetDebugLogging(1, 0, NULL)", fmu.SetDebugLogging, c, 1, 0, None)


def case_overflowing_length(fmu, other):
    """Lengths whose byte size overflows, with 1-element arrays."""
    for name, elem in ACCESSORS.items():
        for n in OVERFLOWING:
            call(f"{name}(n={n})", getattr(fmu, name[4:]), fmu.fresh(), (c_uint * 1)(0), n,
                 (elem * 1)())
    for n in OVERFLOWING:
        call(f"fmi2SetDebugLogging(n={n})", fmu.SetDebugLogging, fmu.fresh(), 1, n,
             (c_char_p * 1)(b"logAll"))
    call(f"fmi2DeSerializeFMUstate(size={SIZE_MAX})", fmu.DeSerializeFMUstate,
         fmu.fresh("step"), create_string_buffer(1), SIZE_MAX, byref(c_void_p()))


def case_huge_length(fmu, other, name):
    """`name` with a length its size check accepts (the largest, then
    UNALLOCATABLE) and 1-element arrays whose first element is already
    invalid: an FMU that checks element by element refuses at element 0,
    one that allocates or copies n elements first dies."""
    fn = getattr(fmu, name[4:])
    for n in (size_limit(name), UNALLOCATABLE):
        label = f"{name}(n={n})"
        if name in ACCESSORS:
            call(label, fn, fmu.fresh(), (c_uint * 1)(UNKNOWN_VR), n, (ACCESSORS[name] * 1)())
        elif name == "fmi2SetDebugLogging":
            call(label, fn, fmu.fresh(), 1, n, (c_char_p * 1)(None))
        else:  # fmi2DeSerializeFMUstate: a 1-byte buffer that is not the magic
            call(label, fn, fmu.fresh("step"), create_string_buffer(1), n, byref(c_void_p()))


def case_null_out_pointers(fmu, other):
    for name, kind in [("fmi2GetStatus", DO_STEP_STATUS),
                       ("fmi2GetRealStatus", LAST_SUCCESSFUL_TIME),
                       ("fmi2GetIntegerStatus", DO_STEP_STATUS),
                       ("fmi2GetBooleanStatus", TERMINATED),
                       ("fmi2GetStringStatus", PENDING_STATUS)]:
        call(f"{name}(value=NULL)", getattr(fmu, name[4:]), fmu.fresh("step"), kind, None)
    call("fmi2GetFMUstate(NULL)", fmu.GetFMUstate, fmu.fresh("step"), None)
    c, state, blob = fmu.state_and_blob()
    call("fmi2SerializedFMUstateSize(size=NULL)", fmu.SerializedFMUstateSize, c, state, None)
    c, state, blob = fmu.state_and_blob()
    call("fmi2SerializeFMUstate(bytes=NULL)", fmu.SerializeFMUstate, c, state, None, len(blob))
    call("fmi2DeSerializeFMUstate(bytes=NULL)", fmu.DeSerializeFMUstate, fmu.fresh("step"),
         None, len(blob), byref(c_void_p()))
    call("fmi2DeSerializeFMUstate(FMUstate=NULL)", fmu.DeSerializeFMUstate, fmu.fresh("step"),
         create_string_buffer(blob, len(blob)), len(blob), None)
    call("fmi2SetFMUstate(NULL)", fmu.SetFMUstate, fmu.fresh("step"), None)
    call("fmi2FreeFMUstate(NULL)", fmu.FreeFMUstate, fmu.fresh("step"), None)


def case_invalid_status_kind(fmu, other):
    for name, out in [("fmi2GetStatus", c_int), ("fmi2GetRealStatus", c_double),
                      ("fmi2GetBooleanStatus", c_int), ("fmi2GetStringStatus", c_char_p)]:
        for kind in (99, -1):
            call(f"{name}(kind={kind})", getattr(fmu, name[4:]), fmu.fresh("step"), kind,
                 byref(out()))


def case_invalid_fmu_type(fmu, other):
    for fmu_type in (0, 7, -1):
        call(f"fmi2Instantiate(fmuType={fmu_type})", fmu.Instantiate, b"typed", fmu_type,
             fmu.guid, None, addressof(CALLBACKS), 0, 1)


def case_non_utf8_strings(fmu, other):
    c = call("fmi2Instantiate(instanceName=ff fe)", fmu.Instantiate, b"\xff\xfe",
             CO_SIMULATION, fmu.guid, None, addressof(CALLBACKS), 0, 1)
    if c:
        call("fmi2DoStep in Instantiated (instanceName=ff fe)", fmu.DoStep, c, 0.0, 0.01, 1)
    call("fmi2Instantiate(fmuResourceLocation=file:///tmp/ff fe)", fmu.Instantiate, b"res",
         CO_SIMULATION, fmu.guid, b"file:///tmp/\xff\xfe", addressof(CALLBACKS), 0, 1)
    call("fmi2Instantiate(fmuGUID=ff fe)", fmu.Instantiate, b"guid", CO_SIMULATION,
         b"\xff\xfe", None, addressof(CALLBACKS), 0, 1)


def case_printf_directives(fmu, other):
    """Host strings with printf directives must reach the logger as text."""
    name = b"%s%n%x%%#"
    c = call("fmi2Instantiate(instanceName=%s%n%x%%#)", fmu.Instantiate, name, CO_SIMULATION,
             fmu.guid, None, addressof(CALLBACKS), 0, 1)
    call("fmi2DoStep in Instantiated", fmu.DoStep, c, 0.0, 0.01, 1)
    call("fmi2SetDebugLogging(categories={%s%n%n%s})", fmu.SetDebugLogging,
         fmu.fresh(name=name), 1, 1, (c_char_p * 1)(b"%s%n%n%s"))
    call("fmi2Instantiate(fmuGUID=%n%n%n%n)", fmu.Instantiate, b"guid", CO_SIMULATION,
         b"%n%n%n%n", None, addressof(CALLBACKS), 0, 1)
    call("fmi2Instantiate(fmuResourceLocation=http://%n%n/%s)", fmu.Instantiate, b"res",
         CO_SIMULATION, fmu.guid, b"http://%n%n/%s", addressof(CALLBACKS), 0, 1)


def case_null_callbacks(fmu, other):
    call("fmi2Instantiate(functions=NULL)", fmu.Instantiate, b"nocb", CO_SIMULATION, fmu.guid,
         None, None, 0, 1)


def case_null_logger(fmu, other):
    """Callbacks without a logger (then with every member NULL): the
    instance works, and the calls that would log do not crash."""
    no_logger = fmi2CallbackFunctions()
    no_logger.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    no_logger.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    for label, callbacks in [("logger=NULL", no_logger), ("all NULL", fmi2CallbackFunctions())]:
        c = call(f"fmi2Instantiate ({label})", fmu.Instantiate, b"quiet", CO_SIMULATION,
                 fmu.guid, None, addressof(callbacks), 0, 1)
        if not c:
            continue
        call(f"fmi2DoStep in Instantiated ({label})", fmu.DoStep, c, 0.0, 0.01, 1)
        call(f"fmi2Reset ({label})", fmu.Reset, c)
        call(f"fmi2GetReal(vr=NULL, n=1) ({label})", fmu.GetReal, c, None, 1, (c_double * 1)())
        call(f"fmi2FreeInstance ({label})", fmu.FreeInstance, c)
        call(f"fmi2Instantiate(fmuGUID=wrong) ({label})", fmu.Instantiate, b"quiet",
             CO_SIMULATION, b"wrong", None, addressof(callbacks), 0, 1)


def case_hostile_blob(fmu, other):
    blob = fmu.state_and_blob()[2]
    rng = random.Random(7)
    flipped = bytearray(blob)
    flipped[len(blob) // 2] ^= 0x01
    for label, data in {
        "valid (control)": blob,
        "random bytes": rng.randbytes(len(blob)),
        "magic + random bytes": blob[:8] + rng.randbytes(len(blob) - 8),
        "truncated to half": blob[:len(blob) // 2],
        "truncated by 1 byte": blob[:-1],
        "one bit flipped": bytes(flipped),
        "other FMU's blob": other.state_and_blob()[2],
        "empty": b"",
    }.items():
        state = c_void_p()
        call(f"fmi2DeSerializeFMUstate({label})", fmu.DeSerializeFMUstate, fmu.fresh("step"),
             create_string_buffer(data, max(len(data), 1)), len(data), byref(state))
        record(f"FMUstate set ({label})", state.value is not None)


def case_hostile_state_handle(fmu, other):
    c, state, _ = fmu.state_and_blob()
    foreign = other.state_and_blob()[1].value
    zeros = create_string_buffer(1 << 16)
    call("fmi2SetFMUstate(zeroed memory)", fmu.SetFMUstate, fmu.fresh("step"), addressof(zeros))
    call("fmi2SetFMUstate(other FMU's state)", fmu.SetFMUstate, fmu.fresh("step"), foreign)
    call("fmi2SerializedFMUstateSize(other FMU's state)", fmu.SerializedFMUstateSize,
         fmu.fresh("step"), foreign, byref(c_size_t()))
    call("fmi2GetFMUstate(*FMUstate = zeroed memory)", fmu.GetFMUstate, fmu.fresh("step"),
         byref(c_void_p(addressof(zeros))))
    call("fmi2FreeFMUstate(other FMU's state)", fmu.FreeFMUstate, fmu.fresh("step"),
         byref(c_void_p(foreign)))
    stale = state.value
    call("fmi2FreeFMUstate", fmu.FreeFMUstate, c, byref(state))
    record("FMUstate NULL after free", state.value is None)
    call("fmi2SetFMUstate(freed state)", fmu.SetFMUstate, fmu.fresh("step"), stale)
    call("fmi2FreeFMUstate(freed state)", fmu.FreeFMUstate, fmu.fresh("step"),
         byref(c_void_p(stale)))


#: Every case function by its command-line name.
CASES = {name[len("case_"):].replace("_", "-"): f
         for name, f in list(globals().items()) if name.startswith("case_")}


def main(case, *fmus):
    install_logger()
    name, _, arg = case.partition(":")
    CASES[name](Fmu(*fmus[:3]), Fmu(*fmus[3:]), *([arg] if arg else []))
    print(json.dumps({"results": RESULTS, "log": LOG}))


if __name__ == "__main__":
    main(*sys.argv[1:])
