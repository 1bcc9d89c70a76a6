#!/usr/bin/env bash
# Every benchmark of docs/performance.md in one command, each printing its ratio table
# (docs/performance.md explains them):
#   1. criterion, native against the C ABI of the packaged FMUs
#      (cargo bench -p auv-bench);
#   2. the same workloads in callgrind instructions per step
#      (scripts/profile.sh; skipped with a note if valgrind is missing);
#   3. the closed loop through fmpy, libcosim and Ecos against the Rust host
#      and plain NumPy, AuvPlant against a PythonFMU plant, NumPy and SciPy
#      (scripts/bench.py).
# Takes 5-10 minutes on two cores. Extra arguments go to bench.py
# (e.g. --repeat 5).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/setup.sh
cargo xtask package
cargo build --release --quiet -p auv-bench --bin auv-campaign
PYTHONPATH=python .venv/bin/python -m auvsim export >/dev/null
echo "== 1. criterion: native against the C ABI"
cargo bench -p auv-bench 2>&1 | sed -n '/^| workload/,$p'
echo
echo "== 2. callgrind: instructions per step"
if command -v valgrind >/dev/null; then scripts/profile.sh; else echo "valgrind missing: skipped"; fi
echo
echo "== 3. masters, PythonFMU, NumPy, SciPy"
PYTHONPATH=python .venv/bin/python scripts/bench.py "$@"
