"""The Python tooling is an installed package (python/pyproject.toml,
installed editable into .venv by scripts/setup.sh): its `auvsim` console
script and `python -m auvsim` work from any directory without PYTHONPATH,
and the package the interpreter imports is this checkout's."""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _clean_env() -> dict:
    return {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}


def test_the_console_script_runs_from_anywhere(tmp_path):
    script = Path(sys.executable).with_name("auvsim")
    assert script.exists(), f"{script} missing: run scripts/setup.sh (it installs python/)"
    p = subprocess.run([str(script), "--help"], cwd=tmp_path, env=_clean_env(),
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("usage: auvsim"), p.stdout[:200]
    for command in ("run", "campaign", "seabed-campaign", "baselines", "export", "list"):
        assert command in p.stdout, command


def test_python_m_auvsim_imports_this_checkout_without_pythonpath(tmp_path):
    p = subprocess.run([sys.executable, "-c", "import auvsim, pathlib; "
                        "print(pathlib.Path(auvsim.__file__).resolve())"],
                       cwd=tmp_path, env=_clean_env(), capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stderr
    assert Path(p.stdout.strip()) == ROOT / "python" / "auvsim" / "__init__.py"
    q = subprocess.run([sys.executable, "-m", "auvsim", "list"], cwd=tmp_path,
                       env=_clean_env(), capture_output=True, text=True, timeout=120)
    assert q.returncode == 0 and "bottom-flat" in q.stdout, q.stderr
