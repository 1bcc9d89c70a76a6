"""The packaged archives themselves (every FMU the workspace builds): ZIP
layout, the model.png icon, exported symbols, glibc requirement, and
silence on stdout/stderr."""

import pathlib
import re
import subprocess
import sys
import textwrap
import zipfile

import pytest
from fmpy import read_model_description
from project_fmus import ROOT, project_fmus

#: The 25 common and 9 Co-Simulation functions of FMI 2.0 (§2.1, §4.2).
FMI2_CS_FUNCTIONS = sorted("""
fmi2GetTypesPlatform fmi2GetVersion fmi2SetDebugLogging fmi2Instantiate fmi2FreeInstance
fmi2SetupExperiment fmi2EnterInitializationMode fmi2ExitInitializationMode fmi2Terminate
fmi2Reset fmi2GetReal fmi2GetInteger fmi2GetBoolean fmi2GetString fmi2SetReal fmi2SetInteger
fmi2SetBoolean fmi2SetString fmi2GetFMUstate fmi2SetFMUstate fmi2FreeFMUstate
fmi2SerializedFMUstateSize fmi2SerializeFMUstate fmi2DeSerializeFMUstate
fmi2GetDirectionalDerivative fmi2SetRealInputDerivatives fmi2GetRealOutputDerivatives
fmi2DoStep fmi2CancelStep fmi2GetStatus fmi2GetRealStatus fmi2GetIntegerStatus
fmi2GetBooleanStatus fmi2GetStringStatus
""".split())

#: Highest glibc symbol version the binaries may need (stated in README.md).
MAX_GLIBC = (2, 34)


FMUS = project_fmus()


@pytest.fixture(params=FMUS, ids=[p.stem for p in FMUS])
def fmu(request):
    return request.param, request.param.stem


def test_zip_layout(fmu):
    path, ident = fmu
    with zipfile.ZipFile(path) as z:
        infos = z.infolist()
        names = sorted(i.filename for i in infos)
        # resources/: the files of the crate's resources/ folder, if it has
        # one (the generation tool names the crate: "fmu-sonar build.rs ...")
        crate = ROOT / read_model_description(str(path)).generationTool.split()[0]
        resources = sorted(f"resources/{p.name}" for p in (crate / "resources").glob("*")
                           if p.is_file())
        assert names == sorted(["modelDescription.xml", f"binaries/linux64/{ident}.so",
                                "documentation/index.html", "model.png", *resources])
        for i in infos:
            assert "\\" not in i.filename and i.filename.isascii()
            assert i.compress_type in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED)
            assert i.extract_version <= 20, "no ZIP64 or newer features"
            assert i.flag_bits & 0x1 == 0, "not encrypted"
        assert z.testzip() is None


def test_model_png_is_a_128_pixel_icon_of_its_own(fmu, tmp_path):
    """FMI 2.0 §2.3: `model.png` at the archive root, the model's icon; read
    by an independent decoder (matplotlib's PNG reader)."""
    import matplotlib.image as mpimg
    import numpy as np
    path, ident = fmu
    with zipfile.ZipFile(path) as z:
        z.extract("model.png", tmp_path)
    img = mpimg.imread(tmp_path / "model.png")
    assert img.shape == (128, 128, 4)
    assert img[64, 64, 3] == 1.0 and img[0, 0, 3] < 0.5, "opaque tile, transparent corners"
    assert len(np.unique(img.reshape(-1, 4), axis=0)) > 20, "drawn, not uniform"
    others = [p for p in FMUS if p != path]
    for other in others:
        with zipfile.ZipFile(other) as z:
            assert z.read("model.png") != (tmp_path / "model.png").read_bytes(), other.stem


def _extract_so(path, ident, tmp_path):
    with zipfile.ZipFile(path) as z:
        return z.extract(f"binaries/linux64/{ident}.so", tmp_path)


def test_only_fmi2_symbols_are_exported(fmu, tmp_path):
    path, ident = fmu
    so = _extract_so(path, ident, tmp_path)
    out = subprocess.run(["nm", "-D", "--defined-only", so], check=True, capture_output=True,
                         text=True).stdout
    names = sorted(line.split()[-1] for line in out.splitlines() if line.strip())
    assert names == FMI2_CS_FUNCTIONS


def test_glibc_requirement(fmu, tmp_path):
    path, ident = fmu
    so = _extract_so(path, ident, tmp_path)
    out = subprocess.run(["objdump", "-T", so], check=True, capture_output=True, text=True).stdout
    versions = {tuple(int(x) for x in v.split(".")) for v in re.findall(r"GLIBC_([0-9.]+)", out)}
    print(ident, "needs GLIBC", ".".join(map(str, max(versions))))
    assert max(versions) <= MAX_GLIBC


def test_fmu_manipulation_toolbox_check_is_clean(fmu):
    """`fmutool -input X.fmu -check` (fmu-manipulation-toolbox 2.0): generic
    conformity and semantic checks against FMI 2.0."""
    path, _ = fmu
    fmutool = pathlib.Path(sys.executable).with_name("fmutool")
    run = subprocess.run([str(fmutool), "-input", str(path), "-check"], capture_output=True,
                         text=True)
    text = run.stdout + run.stderr
    assert run.returncode == 0, text
    assert "This FMU seems to be compliant with FMI-2.0." in text
    assert "No semantic error against the FMI-2 standard." in text
    assert not any(level in text for level in ("ERROR", "WARNING")), text


def test_nothing_is_printed_by_the_fmu(fmu):
    """Run a whole life cycle, including failing calls, in a fresh process
    with a logger that discards messages: stdout and stderr stay empty."""
    path, _ = fmu
    script = textwrap.dedent(f"""
        import math
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
        md = read_model_description({str(path)!r})
        d = extract({str(path)!r})
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(lambda *a: None)
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=d,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="quiet")
        fmu.instantiate(callbacks=cb, loggingOn=True)
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        for k in range(100):
            fmu.doStep(k * 0.01, 0.01)
        for bad in (lambda: fmu.getReal([99999]), lambda: fmu.doStep(7.0, 0.01)):
            try:
                bad()
            except Exception:
                pass
        fmu.reset()
        fmu.freeInstance()
    """)
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert run.stdout == "" and run.stderr == ""


def test_default_experiment_carries_the_designed_step(exported):
    """Every FMU the project ships, the PythonFMUs included, declares the
    10 ms communication step it is designed for (docs/interoperability.md)."""
    from fmpy import read_model_description
    paths = FMUS + [exported / "baseline" / "AuvBaseline.fmu",
                    exported / "thirdparty" / "RemusVehicle.fmu",
                    exported / "thirdparty" / "EchoSounder.fmu"]
    for path in paths:
        d = read_model_description(str(path)).defaultExperiment
        assert d is not None and float(d.stepSize) == 0.01, path.name
        assert (float(d.startTime), float(d.stopTime)) == (0.0, 90.0), path.name
