#!/usr/bin/env bash
# The main job: build and package the FMUs (dist/*.fmu), write the closed
# loop as an SSP archive and an OSP-IS configuration (dist/AuvClosedLoop.ssp,
# dist/osp/), then run every scenario through the fmpy-based master and write
# CSV and PNG plots to out/. Extra arguments are passed to
# `python -m auvsim run` (e.g. scenario names).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/setup.sh
cargo xtask package
PYTHONPATH=python .venv/bin/python -m auvsim export
PYTHONPATH=python .venv/bin/python -m auvsim run "$@"
