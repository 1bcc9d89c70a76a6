"""The instruction budget checker of scripts/profile.sh (docs/performance.md, Budgets)
fails on a deliberately dearer build, naming the row: the profile example
built with auv-bench's `dearer` feature (extra work in its sonar workload)
against the checked-in budget of `native-sonar`. The check of the real
build against every budget is its own stage of scripts/test.sh."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is missing")
def test_a_dearer_build_fails_the_budget_naming_its_row(tmp_path):
    target = ROOT / "target"
    subprocess.run(["cargo", "build", "--release", "--quiet", "-p", "auv-bench", "--example",
                    "profile", "--features", "dearer"], cwd=ROOT, check=True)
    dearer = tmp_path / "profile-dearer"
    shutil.copy(target / "release" / "examples" / "profile", dearer)
    # Put the ordinary build back for anything after this test.
    subprocess.run(["cargo", "build", "--release", "--quiet", "-p", "auv-bench", "--example",
                    "profile"], cwd=ROOT, check=True)
    env = {**os.environ, "AUV_PROFILE_BIN": str(dearer)}
    run = subprocess.run([str(ROOT / "scripts" / "profile.sh"), "--check", "native-sonar"],
                         cwd=ROOT, env=env, capture_output=True, text=True)
    assert run.returncode == 1, run.stdout + run.stderr
    assert "OVER BUDGET: native-sonar" in run.stdout, run.stdout
    # Without --check the table is printed and the run succeeds.
    run = subprocess.run([str(ROOT / "scripts" / "profile.sh"), "native-sonar"], cwd=ROOT,
                         env=env, capture_output=True, text=True)
    assert run.returncode == 0 and "| native-sonar |" in run.stdout, run.stdout + run.stderr
