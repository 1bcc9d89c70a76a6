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


@pytest.fixture
def plant_host(plant_fmu):
    from fmi_host import Host
    host = Host(plant_fmu)
    yield host
    host.close()
