"""FMU state through fmpy: get/set rollback, serialisation across
processes, and refusal of foreign or damaged blobs (docs/fmi-export.md, FMU state)."""

import pickle
import subprocess
import sys
import textwrap

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

FMI_ERROR = 3


def _stepper(host, name):
    fmu = host.slave(name)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    return fmu


def _outputs(host):
    return [v.valueReference for v in host.md.modelVariables
            if v.causality == "output" and v.type == "Real"]


def _drive(host, fmu, t, n):
    """Step n times from t with a deterministic input pattern."""
    vr_in = [v.valueReference for v in host.md.modelVariables
             if v.causality == "input" and v.type == "Real"][:2]
    for k in range(n):
        fmu.setReal(vr_in, [1.0 + 0.001 * k, 2.0 + 0.01 * k])
        fmu.doStep(t, 0.01)
        t += 0.01
    return t


@pytest.mark.parametrize("which", ["plant", "controller"])
def test_capability_flags_are_declared(which, plant_fmu, controller_fmu):
    md = read_model_description(str({"plant": plant_fmu, "controller": controller_fmu}[which]))
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate


@pytest.fixture(params=["plant", "controller"])
def host(request, plant_fmu, controller_fmu):
    from fmi_host import Host
    h = Host({"plant": plant_fmu, "controller": controller_fmu}[request.param])
    yield h
    h.close()


def test_rollback_is_bit_identical(host):
    fmu = _stepper(host, "rollback")
    t = _drive(host, fmu, 0.0, 100)
    state = fmu.getFMUstate()
    _drive(host, fmu, t, 150)
    first = fmu.getReal(_outputs(host))
    fmu.setFMUstate(state)
    _drive(host, fmu, t, 150)
    assert fmu.getReal(_outputs(host)) == first
    fmu.freeFMUstate(state)


SCRIPT = textwrap.dedent("""
    import pickle, sys
    sys.path.insert(0, {tests!r})
    from fmi_host import Host
    from test_fmu_state import _stepper, _drive, _outputs
    host = Host({path!r})
    fmu = _stepper(host, "writer")
    t = _drive(host, fmu, 0.0, 100)
    blob = bytes(fmu.serializeFMUstate(fmu.getFMUstate()))
    _drive(host, fmu, t, 150)
    pickle.dump((t, blob, fmu.getReal(_outputs(host))), sys.stdout.buffer)
""")


def test_state_serialised_in_one_process_restores_in_another(host, tmp_path):
    import pathlib
    script = SCRIPT.format(tests=str(pathlib.Path(__file__).parent), path=host.path)
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, check=True)
    t, blob, expected = pickle.loads(run.stdout)
    fmu = host.slave("reader")
    state = fmu.deSerializeFMUstate(blob)
    fmu.setFMUstate(state)
    _drive(host, fmu, t, 150)
    assert fmu.getReal(_outputs(host)) == expected


def test_foreign_and_damaged_blobs_are_refused(plant_fmu, controller_fmu):
    from fmi_host import Host
    plant, ctrl = Host(plant_fmu), Host(controller_fmu)
    try:
        p = _stepper(plant, "p")
        blob = bytes(p.serializeFMUstate(p.getFMUstate()))
        c = _stepper(ctrl, "c")
        with pytest.raises(FMICallException):
            c.deSerializeFMUstate(blob)
        assert ctrl.messages.has(FMI_ERROR, "fmi2DeSerializeFMUstate", "belongs to GUID",
                                 plant.md.guid)
        damaged = bytearray(blob)
        damaged[len(damaged) // 2] ^= 0xFF
        p2 = plant.slave("p2")
        with pytest.raises(FMICallException):
            p2.deSerializeFMUstate(bytes(damaged))
        assert plant.messages.has(FMI_ERROR, "checksum")
        p3 = plant.slave("p3")
        with pytest.raises(FMICallException):
            p3.deSerializeFMUstate(blob[:-7])
        assert plant.messages.has(FMI_ERROR, "expected payload")
    finally:
        plant.close()
        ctrl.close()
