"""Bad inputs at the C boundary of both FMUs, through fmpy, one child process
per case (the Python half of the issue item "run the process-killing cases
through fmpy in subprocesses so a crash fails the test instead of the
runner"; the Rust half is crates/fmi2-testkit/src/conformance.rs).

Why subprocesses: these are the inputs that kill a process when the FMU
gets them wrong: a NULL, foreign or freed component dereferenced, a NULL
array written, a huge length allocated, a host string used as a printf
format. In the pytest process a segfault or abort would take the runner and
every other result with it. Here each case runs tests/bad_input_child.py in
a child process, which

* loads the FMU the way fmpy does (fmpy.extract, fmpy.fmi2.FMU2Slave) and
  calls the raw C functions on FMU2Slave.dll through ctypes prototypes with
  explicit argtypes, so NULL and huge sizes reach the FMU exactly;
* logs through fmpy's logger proxy (it formats with vsnprintf, as in every
  fmpy simulation) into a callback that records (instance, status,
  category, message);
* writes "call <label>" to stderr before each call and prints the returned
  values and the messages as JSON on stdout at the end.

The parent asserts, per case and FMU: the child exited 0 (a negative return
code is the signal that killed it; the failure names the call that was
running), wrote nothing to stderr but its own trace (a caught Rust panic
still prints there), returned exactly the expected values, and logged the
expected message fragments, which name the function, wherever the FMU has
an instance to log through. Cases without one (NULL or foreign component)
must log nothing at all.

Not covered, by design (docs/robustness.md): a pointer to unmapped memory
passed as the component or an FMU state crashes, as it does in every
exporter; telling it apart would need a process-wide registry of live
instances, which is global mutable state.
"""

import json
import os
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from fmpy import extract, read_model_description

import bad_input_child as child
from bad_input_child import (ACCESSORS, OVERFLOWING, SIZE_MAX, SIZED, UNALLOCATABLE, UNKNOWN_VR,
                             WITH_COMPONENT, size_limit)

CHILD = Path(__file__).with_name("bad_input_child.py")
TIMEOUT = 60    # seconds per child; a case takes about 0.2 s
OK, WARNING, ERROR = 0, 1, 3
TYPES = {"Real", "Integer", "Boolean", "String"}


@dataclass
class Case:
    """One child run. `returns`: every recorded label -> expected value
    (compared as a whole). `logs`: (status, fragment[, instance name]) that
    must each match one logged message; a fragment is a string or a tuple of
    strings that must all be in that message; "{id}" and "{other_guid}"
    stand for this FMU's model identifier and the other FMU's GUID.
    `quiet`: nothing at all may be logged."""
    name: str
    returns: dict
    logs: tuple = ()
    quiet: bool = False


def every(status, **checks):
    """The 30 functions that take a component, then fmi2FreeInstance (void)."""
    return {n: status for n in WITH_COMPONENT} | {"fmi2FreeInstance": None} | checks


def vr_type(name):
    return next(t for t in TYPES if name.endswith(t))


STATUS_GETTERS = ["fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
                  "fmi2GetBooleanStatus", "fmi2GetStringStatus"]
STATUS_FNS = {  # getter -> how it refuses an unknown kind (fmi2GetIntegerStatus has none)
    "fmi2GetStatus": "is not an fmi2Status kind",
    "fmi2GetRealStatus": "has no Real value",
    "fmi2GetBooleanStatus": "has no Boolean value",
    "fmi2GetStringStatus": "has no String value",
}
BLOBS = {  # label in the child -> what the refusal says (None: accepted)
    "valid (control)": None,
    "random bytes": "not a serialized FMU state of this project (wrong magic)",
    "magic + random bytes": "serialized FMU state has layout version",
    "truncated to half": ("serialized FMU state has", "bytes after the header, expected payload"),
    "truncated by 1 byte": ("serialized FMU state has", "bytes after the header, expected payload"),
    "one bit flipped": "serialized FMU state is corrupted (checksum mismatch)",
    "other FMU's blob": "serialized FMU state belongs to GUID '{other_guid}'",
    "empty": "truncated serialized FMU state: magic missing",
}
NOT_OURS = "FMUstate was not created by this FMU (or was already freed)"

CASES = [
    # -- the component pointer: nothing to log through, so nothing may be logged
    Case("null-component", every(ERROR), quiet=True),
    Case("zeroed-memory", every(ERROR, **{"memory unchanged": True}), quiet=True),
    Case("random-memory", every(ERROR, **{"memory unchanged": True}), quiet=True),
    Case("misaligned-component", every(ERROR, **{"instance still works": True}), quiet=True),
    Case("other-fmus-instance", every(ERROR, **{"other instance unchanged": True,
                                                "other instance still works": True}),
         quiet=True),
    Case("use-after-free", every(ERROR), quiet=True),
    # -- arrays and lengths
    Case("null-arrays",
         {f"{n}({a}=NULL, n=1)": ERROR for n in ACCESSORS for a in ("vr", "value")}
         | {"fmi2SetDebugLogging(categories=NULL, n=1)": ERROR,
            "fmi2SetDebugLogging(categories={NULL}, n=1)": ERROR},
         [(ERROR, f"{n}: {a} is NULL but its length is 1") for n in ACCESSORS
          for a in ("vr", "value")]
         + [(ERROR, "fmi2SetDebugLogging: categories is NULL but its length is 1"),
            (ERROR, "fmi2SetDebugLogging: categories[0] is NULL")]),
    Case("zero-length-null-arrays",
         {f"{n}(NULL, 0, NULL)": OK for n in ACCESSORS} | {"fmi2SetDebugLogging(1, 0, NULL)": OK},
         quiet=True),
    Case("overflowing-length",
         {f"{n}(n={k})": ERROR for n in [*ACCESSORS, "fmi2SetDebugLogging"] for k in OVERFLOWING}
         | {f"fmi2DeSerializeFMUstate(size={SIZE_MAX})": ERROR},
         [(ERROR, f"{n}: vr: length {k} is too large") for n in ACCESSORS for k in OVERFLOWING]
         + [(ERROR, f"fmi2SetDebugLogging: categories: length {k} is too large")
            for k in OVERFLOWING]
         + [(ERROR, f"fmi2DeSerializeFMUstate: serializedState: length {SIZE_MAX} is too large")]),
    # a length the FMU's size check accepts, 1-element arrays whose element 0 is
    # already invalid: refused there, or the FMU dies allocating/reading n elements;
    # one child per function
    *[Case(f"huge-length:{n}", {f"{n}(n={k})": ERROR for k in (size_limit(n), UNALLOCATABLE)},
           [(ERROR, f"{n}: unknown {vr_type(n)} value reference {UNKNOWN_VR}"
             if n in ACCESSORS else f"{n}: ")])
      for n in SIZED],
    # -- out pointers and enums
    Case("null-out-pointers",
         {f"{n}(value=NULL)": ERROR for n in STATUS_GETTERS}
         | {"fmi2GetFMUstate(NULL)": ERROR, "fmi2SerializedFMUstateSize(size=NULL)": ERROR,
            "fmi2SerializeFMUstate(bytes=NULL)": ERROR,
            "fmi2DeSerializeFMUstate(bytes=NULL)": ERROR,
            "fmi2DeSerializeFMUstate(FMUstate=NULL)": ERROR,
            "fmi2SetFMUstate(NULL)": ERROR,
            "fmi2FreeFMUstate(NULL)": OK},   # a documented no-op
         [(ERROR, f"{n}: value is NULL or misaligned") for n in STATUS_GETTERS]
         + [(ERROR, "fmi2GetFMUstate: FMUstate is NULL or misaligned"),
            (ERROR, "fmi2SerializedFMUstateSize: size is NULL or misaligned"),
            (ERROR, "fmi2SerializeFMUstate: serializedState is NULL but its length is"),
            (ERROR, "fmi2DeSerializeFMUstate: serializedState is NULL but its length is"),
            (ERROR, "fmi2DeSerializeFMUstate: FMUstate is NULL or misaligned"),
            (ERROR, "fmi2SetFMUstate: FMUstate is NULL")]),
    Case("invalid-status-kind",
         {f"{n}(kind={k})": ERROR for n in STATUS_FNS for k in (99, -1)},
         # the message shows the int the host passed
         [(ERROR, (f"{n}: status kind {k} ", text)) for n, text in STATUS_FNS.items()
          for k in (99, -1)]),
    Case("invalid-fmu-type",
         {f"fmi2Instantiate(fmuType={t})": "NULL" for t in (0, 7, -1)},
         [(ERROR, f"fmi2Instantiate: fmuType = {t} requested, but {{id}} supports only "
                  "fmi2CoSimulation (1)", "typed") for t in (0, 7, -1)]),
    # -- host strings
    Case("non-utf8-strings",   # accepted; shown lossily, the logger gets the raw bytes
         {"fmi2Instantiate(instanceName=ff fe)": "instance",
          "fmi2DoStep in Instantiated (instanceName=ff fe)": ERROR,
          "fmi2Instantiate(fmuResourceLocation=file:///tmp/ff fe)": "instance",
          "fmi2Instantiate(fmuGUID=ff fe)": "NULL"},
         [(OK, "fmi2Instantiate: {id} instance '\ufffd\ufffd' created", "\\xff\\xfe"),
          (ERROR, "fmi2DoStep: illegal call sequence: not allowed in state Instantiated",
           "\\xff\\xfe"),
          (WARNING, "fmi2Instantiate: fmuResourceLocation ignored: 'file:///tmp/\ufffd\ufffd' "
                    "is not UTF-8", "res"),
          (ERROR, "fmi2Instantiate: fmuGUID '\ufffd\ufffd' does not match", "guid")]),
    Case("printf-directives",  # '#' is doubled in messages: FMI 2.0 escaping of #r12#
         {"fmi2Instantiate(instanceName=%s%n%x%%#)": "instance",
          "fmi2DoStep in Instantiated": ERROR,
          "fmi2SetDebugLogging(categories={%s%n%n%s})": ERROR,
          "fmi2Instantiate(fmuGUID=%n%n%n%n)": "NULL",
          "fmi2Instantiate(fmuResourceLocation=http://%n%n/%s)": "instance"},
         [(OK, "fmi2Instantiate: {id} instance '%s%n%x%%##' created", "%s%n%x%%#"),
          (ERROR, "fmi2DoStep: illegal call sequence", "%s%n%x%%#"),
          (ERROR, "fmi2SetDebugLogging: unknown log category '%s%n%n%s'", "%s%n%x%%#"),
          (ERROR, "fmi2Instantiate: fmuGUID '%n%n%n%n' does not match", "guid"),
          (WARNING, "fmi2Instantiate: fmuResourceLocation ignored: 'http://%n%n/%s' is not a "
                    "file URI", "res")]),
    # -- callbacks
    Case("null-callbacks", {"fmi2Instantiate(functions=NULL)": "NULL"}, quiet=True),
    Case("null-logger",
         {f"{call} ({cbs})": value for cbs in ("logger=NULL", "all NULL")
          for call, value in [("fmi2Instantiate", "instance"),
                              ("fmi2DoStep in Instantiated", ERROR), ("fmi2Reset", OK),
                              ("fmi2GetReal(vr=NULL, n=1)", ERROR), ("fmi2FreeInstance", None),
                              ("fmi2Instantiate(fmuGUID=wrong)", "NULL")]},
         quiet=True),
    # -- FMU states
    Case("hostile-blob",
         {f"fmi2DeSerializeFMUstate({b})": OK if why is None else ERROR
          for b, why in BLOBS.items()}
         | {f"FMUstate set ({b})": why is None for b, why in BLOBS.items()},
         [(ERROR, ("fmi2DeSerializeFMUstate: ", *([why] if isinstance(why, str) else why)))
          for why in BLOBS.values() if why]),
    Case("hostile-state-handle",
         {"fmi2SetFMUstate(zeroed memory)": ERROR, "fmi2SetFMUstate(other FMU's state)": ERROR,
          "fmi2SerializedFMUstateSize(other FMU's state)": ERROR,
          "fmi2GetFMUstate(*FMUstate = zeroed memory)": ERROR,
          "fmi2FreeFMUstate(other FMU's state)": ERROR,
          "fmi2FreeFMUstate": OK, "FMUstate NULL after free": True,
          "fmi2SetFMUstate(freed state)": ERROR, "fmi2FreeFMUstate(freed state)": ERROR},
         [(ERROR, f"{n}: {NOT_OURS}") for n in ["fmi2SetFMUstate", "fmi2SerializedFMUstateSize",
                                                "fmi2GetFMUstate", "fmi2FreeFMUstate"]]),
]
FMUS = pytest.mark.parametrize("which", ["plant_fmu", "controller_fmu"],
                               ids=["plant", "controller"])


@pytest.fixture(scope="module")
def fmus(plant_fmu, controller_fmu, tmp_path_factory):
    """fixture name -> (unzipdir, model identifier, GUID), extracted once."""
    out = {}
    for name, path in [("plant_fmu", plant_fmu), ("controller_fmu", controller_fmu)]:
        md = read_model_description(str(path))
        unzipdir = extract(str(path), unzipdir=str(tmp_path_factory.mktemp(name)))
        out[name] = (unzipdir, md.coSimulation.modelIdentifier, md.guid)
    return out


def run_child(case, this, other):
    """Run one case in a child; fail the test (not the runner) if it dies."""
    argv = [sys.executable, str(CHILD), case, *this, *other]
    env = dict(os.environ, RUST_BACKTRACE="0")   # compact stderr in failure messages
    command = " ".join(f"'{a}'" for a in argv)
    try:
        r = subprocess.run(argv, capture_output=True, text=True, timeout=TIMEOUT, env=env)
    except subprocess.TimeoutExpired as e:
        pytest.fail(f"child hung for {TIMEOUT} s; stderr:\n{e.stderr}\ncommand: {command}")
    calls = [line[5:] for line in r.stderr.splitlines() if line.startswith("call ")]
    if r.returncode < 0:
        sig = signal.Signals(-r.returncode).name
        pytest.fail(f"child killed by {sig} (return code {r.returncode}) in "
                    f"{calls[-1] if calls else 'setup'}\n--- stderr ---\n{r.stderr[-3000:]}"
                    f"\ncommand: {command}", pytrace=False)
    assert r.returncode == 0, f"child failed:\n{r.stderr[-3000:]}\ncommand: {command}"
    noise = [line for line in r.stderr.splitlines() if not line.startswith("call ")]
    assert not noise, "the FMU wrote to stderr:\n" + r.stderr[-3000:]
    return json.loads(r.stdout)


def check_logs(case, log, model_id, other_guid):
    if case.quiet:
        assert log == [], "nothing may be logged without an instance to log through"
    for status, fragment, *name in case.logs:
        parts = (fragment,) if isinstance(fragment, str) else fragment
        parts = [p.replace("{id}", model_id).replace("{other_guid}", other_guid) for p in parts]
        assert any(s == status and all(p in m for p in parts) and name in ([], [n])
                   for n, s, _, m in log), \
            f"no message with status {status}{' from ' + name[0] if name else ''} " \
            f"containing {parts}; logged:\n" + "\n".join(map(str, log))


@FMUS
@pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)
def test_bad_input(case, which, fmus):
    this = fmus[which]
    other = next(v for k, v in fmus.items() if k != which)
    out = run_child(case.name, this, other)
    assert out["results"] == case.returns
    check_logs(case, out["log"], this[1], other[2])


@FMUS
def test_use_after_free_with_reused_address(which, fmus):
    """A freed component whose address the next fmi2Instantiate got back from
    the allocator. A magic number cannot tell the stale handle from the live
    one (guard.rs says so), so the call reaches the new instance; FMI 2.0
    leaves a call with a freed component undefined. Asserted: no crash, and
    the stale call behaves exactly as a call on the new instance (which is in
    Initialization Mode) or is refused (docs/robustness.md, "limits")."""
    this = fmus[which]
    out = run_child("use-after-free-address-reused", this,
                    next(v for k, v in fmus.items() if k != which))
    res = out["results"]
    assert res["fmi2DoStep(stale)"] == ERROR
    assert res["fmi2GetReal(stale)"] in (OK, ERROR)


def test_prototypes_cover_every_export():
    from test_archive import FMI2_CS_FUNCTIONS
    assert sorted(child.PROTOTYPES) == FMI2_CS_FUNCTIONS
    assert len(WITH_COMPONENT) == 30 and len(ACCESSORS) == 8
