"""Declared dependencies against the code (docs/interoperability.md), for every FMU the
workspace builds (each `fmu-*` crate; a new one is picked up without
touching this file).

For every known (each input and each parameter that is not constant) the
FMU is initialised once with that known perturbed through the FMI API, and
every InitialUnknown read after `fmi2ExitInitializationMode` is compared
with an unperturbed run: a value may change only where
`ModelStructure/InitialUnknowns` lists the known (or lists no
`dependencies` at all: "depends on every known", conservative by the
standard's definition). Where an explicit list names a known, the change
must be observed at one of the base points (the defaults, and the base
points below where the defaults make a dependency vanish, e.g. a thruster
at rest has no thrust whatever the propeller), or the declaration must be
listed in CONSERVATIVE with its reason.

Direct feedthrough (`ModelStructure/Outputs`): after 1 s of steps, each
input is perturbed without stepping and every output read again; an output
may change only if its `dependencies` list the input (all of today's FMUs
declare none), and a listed input must change it.
"""

import math
import shutil
import tempfile
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
from project_fmus import project_fmus

#: Extra base points per model: where the defaults hide a declared
#: dependency (the value is 0, saturated or quantised away whatever the
#: known, or a branch is not taken).
_SONAR_POSE = {"x": 10.0, "z": 5.0, "theta": 0.1}
_CONTROLLER_AHRS = {"use_attitude_sensor": True, "theta_meas": 0.05, "q_meas": 0.01}
#: u at u_ref: the depth law is engaged at the start.
_CONTROLLER_DEPTH = {"u": 2.0, "z": 3.0, "z_ref": 5.0, "z_ref_dot": 0.1, "z_ref_ddot": 0.01,
                     "u_ref": 2.0, "u_ref_dot": 0.05, "shape_reference": False}
#: u below u_ref: the speed law is working, the depth law not yet.
_CONTROLLER_SPEED = {"u": 1.5, "z": 3.0, "z_ref": 5.0, "z_ref_dot": 0.1, "z_ref_ddot": 0.01,
                     "u_ref": 1.8, "u_ref_dot": 0.05}
BASE_POINTS = {
    "AuvThruster": [{"rpm0": 1000.0, "u": 1.0}],
    "AuvPlant": [{"u0": 1.5, "w0": 0.1, "q0": 0.05, "theta0": 0.1, "z0": 3.0, "x0": 2.0}],
    # Off zero, so that quantisation and noise show.
    "AuvDepthSensor": [{"z_true": 3.337, "u_true": 1.234, "theta_true": 0.0123,
                        "q_true": 0.0045}],
    "AuvGuidance": [{"range_down": 5.0, "range_forward": 7.1, "z": 20.0, "theta": 0.05,
                     "u": 2.0}],
    "AuvSonar": [
        # Over a ramp, a step and a seamount: the seabed's parameters and x.
        {**_SONAR_POSE, "seabed_profile": 1, "seabed_x0": 5.0},
        {**_SONAR_POSE, "seabed_profile": 1, "seabed_x0": 5.0, "ideal": True},
        {**_SONAR_POSE, "seabed_profile": 3, "seabed_x0": 10.5},
        {**_SONAR_POSE, "seabed_profile": 4, "seabed_x0": 5.0},
        # At the range limits of the downward (20 m) and forward
        # beams (the forward cone's near edge: 26.8 m), and in an outage: the
        # limits, the no-echo value, the window.
        {**_SONAR_POSE, "range_max": 19.0},
        {**_SONAR_POSE, "range_max": 19.0, "ideal": True},
        {**_SONAR_POSE, "range_min": 18.5},
        {**_SONAR_POSE, "outage_duration": 1.0},
        {"x": 10.0, "z": 5.0, "range_max": 26.5},
        {"x": 10.0, "z": 5.0, "range_min": 26.0},
        # Where seed 1's first draws fall: a dropout or spike probability
        # the perturbation moves across that draw, per beam (found by a scan
        # of 0.05-0.85).
        {"x": 10.0, "z": 5.0, "spike_size": 2.0, "dropout": 0.5},
        {"x": 10.0, "z": 5.0, "spike_size": 2.0, "dropout": 0.85},
        {"x": 10.0, "z": 5.0, "spike_size": 2.0, "spike_probability": 0.15},
        {"x": 10.0, "z": 5.0, "spike_size": 2.0, "spike_probability": 0.55},
        # Both beams' first readings a spike: its size.
        {"x": 10.0, "z": 5.0, "spike_size": 2.0, "spike_probability": 0.7},
    ],
    "AuvController": [
        {**_CONTROLLER_AHRS, **_CONTROLLER_SPEED},
        _CONTROLLER_DEPTH,
        {**_CONTROLLER_DEPTH, "ideal_sensors": True},
        {**_CONTROLLER_DEPTH, **_CONTROLLER_AHRS},
        {**_CONTROLLER_SPEED, "ideal_sensors": True},
        # The thrust at its bounds; a speed error inside the boundary layer;
        # the depth law's engagement at u_min from either side.
        {"u": 0.2, "u_ref": 2.0},
        {"u": 3.0, "u_ref": 0.5},
        {**_CONTROLLER_DEPTH, "u": 1.9995},
        {**_CONTROLLER_DEPTH, "u": 0.52, "u_ref": 0.52},
        {**_CONTROLLER_DEPTH, "u": 0.49, "u_ref": 0.5},
        # A vehicle at the edge of trimmability (a recovery counted at the
        # start); the depth error inside the integral's band; no shaper.
        {"W": 330.0, "u_ref": 0.5},
        {"W": 328.95, "u_ref": 0.0},
        {**_CONTROLLER_DEPTH, "z_ref": 3.55, "z_ref_dot": 0.0, "z_ref_ddot": 0.0},
        {"u": 2.0, "z": 3.0, "z_ref": 5.0, "shaper_bandwidth": 0.0},
    ],
}

#: Explicit declarations not observable through the initial values, with
#: the reason.
_SEABED_FILE = ("a String parameter (this test perturbs numbers); the file's seabed is "
                "read when the model is built in Initialization Mode and the first ping is "
                "taken over it (tests/test_sonar.py runs the shipped files)")
_TRIM = ("recoveries counts a trim that fails at the start, and every vehicle-model "
         "parameter enters the trim's residual (auv_dynamics::trim::level_trim); only a "
         "vehicle at the edge of trimmability shows one, which the base points here are for "
         "W, B, zG, xB, zB, u_min and u_ref")
_AT_THE_LIMIT = ("moves the valid flag only where the first reading crosses range_min or "
                 "range_max (the base points here show range_min and range_max themselves "
                 "doing so); the range it moves is observed")
CONSERVATIVE: dict[tuple[str, str, str], str] = {
    **{("AuvController", "recoveries", k): _TRIM
       for k in (
                 "m", "Iyy", "xG", "X_qq", "X_udot", "X_wq", "X_qdelta", "X_ww", "X_wdelta",
                 "X_deltadelta", "X_uabsu", "Z_qdot", "Z_wdot", "Z_uq", "Z_uw", "Z_uudelta",
                 "Z_wabsw", "Z_qabsq", "M_qdot", "M_wdot", "M_uq", "M_uw", "M_uudelta", "M_wabsw",
                 "M_qabsq")},
    **{("AuvSonar", out, "seabed_file"): _SEABED_FILE
       for out in ("range_down", "valid_down", "range_forward", "valid_forward", "altitude_true")},
    **{("AuvSonar", f"valid_{beam}", k): _AT_THE_LIMIT for beam in ("down", "forward")
       for k in ("x", "z", "theta", f"angle_{beam}", f"half_width_{beam}", "resolution", "sigma",
                 "sigma_rel", "spike_probability", "spike_size", "seabed_profile",
                 "seabed_depth", "seabed_x0", "seabed_length", "seabed_height", "seabed_slope")},
}


FMUS = project_fmus()


class Fmu:
    """One extracted FMU and its declared structure."""

    def __init__(self, path: Path):
        self.md = read_model_description(str(path))
        self.dir = tempfile.mkdtemp(prefix="deps-")
        with zipfile.ZipFile(path) as z:
            z.extractall(self.dir)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.knowns = [v for v in self.md.modelVariables
                       if v.causality == "input" or (v.causality == "parameter"
                                                     and v.variability != "constant")]
        self.knowns = [v for v in self.knowns if v.type in ("Real", "Integer", "Boolean",
                                                            "Enumeration")]

    def close(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def instance(self, name="deps"):
        s = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                      modelIdentifier=self.md.coSimulation.modelIdentifier,
                      instanceName=name)
        s.instantiate(loggingOn=False)
        return s

    @staticmethod
    def set(s, v, value):
        vr = [v.valueReference]
        if v.type == "Real":
            s.setReal(vr, [float(value)])
        elif v.type == "Boolean":
            s.setBoolean(vr, [bool(value)])
        else:
            s.setInteger(vr, [int(value)])

    @staticmethod
    def get(s, v):
        vr = [v.valueReference]
        if v.type == "Real":
            return s.getReal(vr)[0]
        if v.type == "Boolean":
            return s.getBoolean(vr)[0]
        return s.getInteger(vr)[0]

    def start(self, v):
        if v.start is None:
            return 0.0 if v.type == "Real" else 0
        if v.type == "Real":
            return float(v.start)
        if v.type == "Boolean":
            return v.start in (True, "true", "1", 1)
        return int(v.start)

    def perturbed(self, v, base):
        """A value of `v` different from `base`, inside its range."""
        if v.type == "Boolean":
            return not base
        lo = -math.inf if v.min is None else float(v.min)
        hi = math.inf if v.max is None else float(v.max)
        if v.type in ("Integer", "Enumeration"):
            for c in (base + 1, base - 1):
                if lo <= c <= hi and (v.type == "Integer" or any(
                        int(i.value) == c for i in v.declaredType.items)):
                    return c
            return None
        for c in (base * 1.1 + 0.05, base * 0.9 - 0.05, base * 1.01 + 1e-3,
                  base * 0.99 - 1e-3):
            if lo <= c <= hi and c != base:
                return c
        return None

    def initial_values(self, settings: dict):
        """InitialUnknowns after initialisation with `settings` applied;
        None if the FMU refused them."""
        s = self.instance()
        try:
            s.setupExperiment(startTime=0.0)
            for name, value in settings.items():
                self.set(s, self.vars[name], value)
            s.enterInitializationMode()
            s.exitInitializationMode()
            return {u.variable.name: self.get(s, u.variable)
                    for u in self.md.initialUnknowns}
        except Exception:
            return None
        finally:
            try:
                s.terminate()
            except Exception:
                pass
            s.freeInstance()


def _changed(a, b):
    if isinstance(a, float) or isinstance(b, float):
        return not (a == b or (math.isnan(a) and math.isnan(b)))
    return a != b


@pytest.fixture(params=FMUS, ids=[p.stem for p in FMUS], scope="module")
def fmu(request):
    f = Fmu(request.param)
    yield f
    f.close()


def test_initial_unknowns_depend_only_on_what_the_xml_declares(fmu):
    model = fmu.md.modelName
    declared = {u.variable.name: (None if u.dependencies is None
                                  else {d.name for d in u.dependencies})
                for u in fmu.md.initialUnknowns}
    assert declared, f"{model}: no InitialUnknowns"
    observed = {name: set() for name in declared}
    bases = [{}] + BASE_POINTS.get(model, [])
    for base in bases:
        ref = fmu.initial_values(base)
        assert ref is not None, f"{model}: initialisation at {base} failed"
        tried = 0
        for k in fmu.knowns:
            b = base.get(k.name, fmu.start(k))
            p = fmu.perturbed(k, b)
            if p is None:
                continue
            got = fmu.initial_values({**base, k.name: p})
            if got is None:
                continue  # the perturbed value was refused: no dependency measured
            tried += 1
            for name, value in got.items():
                if _changed(value, ref[name]):
                    observed[name].add(k.name)
                    deps = declared[name]
                    assert deps is None or k.name in deps, (
                        f"{model}.{name}: initial value {ref[name]!r} -> {value!r} when "
                        f"{k.name} {b!r} -> {p!r} (base {base}), but InitialUnknowns "
                        f"declares only {sorted(deps)}")
        assert tried >= len(fmu.knowns) // 2, f"{model}: too few knowns could be perturbed"
    for name, deps in declared.items():
        for d in deps or ():
            assert d in observed[name] or (model, name, d) in CONSERVATIVE, (
                f"{model}.{name}: declared to depend initially on {d}, but no change "
                f"was observed at {bases}: fix the declaration or document it in "
                "CONSERVATIVE")


def test_outputs_have_only_the_declared_direct_feedthrough(fmu):
    model = fmu.md.modelName
    inputs = [v for v in fmu.md.modelVariables if v.causality == "input"]
    outputs = fmu.md.outputs
    assert outputs, f"{model}: no Outputs"
    s = fmu.instance()
    try:
        s.setupExperiment(startTime=0.0)
        for name, value in (BASE_POINTS.get(model) or [{}])[0].items():
            fmu.set(s, fmu.vars[name], value)
        s.enterInitializationMode()
        s.exitInitializationMode()
        for k in range(100):
            s.doStep(currentCommunicationPoint=k * 0.01, communicationStepSize=0.01)
        ref = {o.variable.name: fmu.get(s, o.variable) for o in outputs}
        for i in inputs:
            b = fmu.get(s, i)
            p = fmu.perturbed(i, b)
            assert p is not None, f"{model}.{i.name}: cannot perturb"
            fmu.set(s, i, p)
            for o in outputs:
                deps = {d.name for d in o.dependencies or ()}
                value = fmu.get(s, o.variable)
                if i.name in deps:
                    assert _changed(value, ref[o.variable.name]), (
                        f"{model}.{o.variable.name}: declared to depend directly on "
                        f"{i.name}, but setting it ({b!r} -> {p!r}) changed nothing")
                else:
                    assert not _changed(value, ref[o.variable.name]), (
                        f"{model}.{o.variable.name}: {ref[o.variable.name]!r} -> {value!r} "
                        f"when {i.name} {b!r} -> {p!r} without a step: direct feedthrough "
                        "that Outputs does not declare")
            fmu.set(s, i, b)
    finally:
        s.terminate()
        s.freeInstance()


@pytest.mark.parametrize("scenario", ["nominal", "vehicle-realistic", "bottom-flat"])
def test_the_shipped_systems_have_no_algebraic_loop_at_initialisation(scenario):
    """The declared initial dependencies and the scenario's connections as
    one graph (a connection from an output to an input, an InitialUnknown
    from each known it lists to it; no attribute: from every input): no
    cycle, so an importer that orders the initialisation by the
    declarations (OMSimulator does) needs no loop solving."""
    from auvsim.scenarios import SCENARIOS
    system = SCENARIOS[scenario].build(FMUS[0].parent)
    edges: dict[str, set[str]] = {}
    for instance, path in system.fmus.items():
        md = read_model_description(str(path))
        inputs = [v.name for v in md.modelVariables if v.causality == "input"]
        for u in md.initialUnknowns:
            deps = inputs if u.dependencies is None else [d.name for d in u.dependencies
                                                          if d.causality == "input"]
            for d in deps:
                edges.setdefault(f"{instance}.{d}", set()).add(f"{instance}.{u.variable.name}")
    for c in system.connections:
        a, b = (x.strip() for x in c.split("->"))
        edges.setdefault(a, set()).add(b)
    state: dict[str, int] = {}

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for nxt in edges.get(node, ()):
            if state.get(nxt) == 1:
                raise AssertionError(f"{scenario}: loop {' -> '.join(path + [node, nxt])}")
            if nxt not in state:
                visit(nxt, path + [node])
        state[node] = 2

    for node in list(edges):
        if node not in state:
            visit(node, [])
