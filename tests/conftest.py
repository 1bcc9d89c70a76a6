import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
DIST = ROOT / "dist"
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "python"))


def _fmu(name):
    path = DIST / f"{name}.fmu"
    if not path.exists():
        pytest.fail(f"{path} is missing: build it with `cargo xtask package` "
                    "(scripts/test.sh does this first)")
    return path


@pytest.fixture(scope="session")
def plant_fmu():
    return _fmu("AuvPlant")


@pytest.fixture(scope="session")
def controller_fmu():
    return _fmu("AuvController")


@pytest.fixture(scope="session")
def exported(plant_fmu, controller_fmu, tmp_path_factory):
    """What the documented `python -m auvsim export` writes (SSP archives,
    OSP-IS directories, container, PythonFMUs), from the packaged FMUs."""
    import subprocess
    out = tmp_path_factory.mktemp("export")
    run = subprocess.run([sys.executable, "-m", "auvsim", "export", "--dist",
                          str(plant_fmu.parent), "--out", str(out)],
                         capture_output=True, text=True, cwd=ROOT,
                         env={"PYTHONPATH": str(ROOT / "python"), "PATH": ""})
    assert run.returncode == 0, run.stderr
    return out


@pytest.fixture
def plant_host(plant_fmu):
    from fmi_host import Host
    host = Host(plant_fmu)
    yield host
    host.close()


@pytest.fixture(scope="session")
def binary():
    """target/release/auv-campaign, the campaign's native host."""
    from auvsim import campaign
    try:
        return campaign.check_binary()
    except FileNotFoundError as e:
        pytest.fail(str(e))
