"""The throughput script (docs/performance.md) end to end on a few draws: both
campaigns run on a real local Dask cluster, the table is written between the
markers of a copy of docs/performance.md, with every draw done."""

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_the_throughput_table_is_measured_and_written(plant_fmu, tmp_path):
    docs = tmp_path / "performance.md"
    shutil.copy(ROOT / "docs" / "performance.md", docs)
    p = subprocess.run([sys.executable, "-m", "auvsim.throughput", "--workers", "2",
                        "--realistic-draws", "50", "--seabed-draws", "2", "--dist",
                        str(plant_fmu.parent), "--docs", str(docs)],
                       capture_output=True, text=True, cwd=ROOT,
                       env={"PYTHONPATH": str(ROOT / "python"), "PATH": ""})
    assert p.returncode == 0, p.stdout + p.stderr
    text = docs.read_text()
    block = text.split("do not edit -->", 1)[1].split("<!-- /throughput -->", 1)[0]
    rows = [line for line in block.splitlines() if line.startswith("| realistic")
            or line.startswith("| random seabed")]
    assert len(rows) == 2, block
    assert "| 50 |" in rows[0] and "| 2 |" in rows[1], rows
    assert "Failed draws: 0 and 0." in block, block
    original = (ROOT / "docs" / "performance.md").read_text()
    before, rest = original.split("do not edit -->", 1)
    after = rest.split("<!-- /throughput -->", 1)[1]
    assert text.startswith(before) and text.endswith(after), "only the marked block changes"
