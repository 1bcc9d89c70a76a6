#!/usr/bin/env bash
# Every test: formatting, clippy (warnings are errors), the Rust tests, the
# generated docs being current, packaging, the instruction budgets of every
# benchmark workload (scripts/profile.sh --check), ruff and mypy on the Python
# code, the Python (fmpy) tests against the packaged FMUs, and the valgrind
# memory check of the FMU binaries.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/setup.sh
echo "== cargo fmt --check"; cargo fmt --all -- --check
echo "== cargo clippy"; cargo clippy --workspace --all-targets --quiet -- -D warnings
# Package first: some Rust tests (auv-bench) load the packaged FMUs.
echo "== cargo xtask package"; cargo xtask package
echo "== cargo build auv-campaign auv-master"; cargo build --release --quiet -p auv-bench --bin auv-campaign --bin auv-master
echo "== cargo test"; cargo test --workspace --quiet
echo "== instruction budgets (callgrind, crates/auv-bench/budgets.csv)"; scripts/profile.sh --check
echo "== ruff"; .venv/bin/ruff check --config python/pyproject.toml python tests scripts
echo "== mypy"; (cd python && ../.venv/bin/mypy --config-file pyproject.toml)
echo "== pytest"; PYTHONPATH=python .venv/bin/python -m pytest -q "$@"
echo "== memcheck (10,000 cycles per FMU under valgrind, AuvController 1000)"; scripts/memcheck.sh
