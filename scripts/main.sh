#!/usr/bin/env bash
# The main job: build and package the FMUs (dist/*.fmu), write the closed
# loop and the four-FMU vehicle as SSP archives and OSP-IS configurations
# (dist/AuvClosedLoop.ssp, dist/osp/, dist/AuvVehicle.ssp, dist/osp-vehicle/,
# the container FMU, the third-party plant), run every scenario through the
# fmpy-based master and write CSV and PNG plots to out/, then run the
# 1000-draw Monte-Carlo campaign on a local Dask cluster with the paper's
# exact measurements (out/campaign/), with the realistic devices
# (out/campaign-realistic/) and with the AHRS too (out/campaign-ahrs/), and
# the six-FMU bottom follower over 200 random seabeds with two beams and
# with one in the native master (out/seabed-campaign/), the ideal follower's limits over the
# bottom scenarios (out/follower-limits.md) and the depth reference the
# vehicle can fly (out/flyable/).
# Extra arguments are passed to `python -m auvsim run` (e.g. scenario names).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/setup.sh
cargo xtask package
cargo build --release --quiet -p auv-bench --bin auv-campaign --bin auv-master
PYTHONPATH=python .venv/bin/python -m auvsim export
PYTHONPATH=python .venv/bin/python -m auvsim run "$@"
PYTHONPATH=python .venv/bin/python -m auvsim campaign --runs 1000 --seed 1 --no-progress
PYTHONPATH=python .venv/bin/python -m auvsim campaign --runs 1000 --seed 1 --no-progress \
    --realistic --out out/campaign-realistic
PYTHONPATH=python .venv/bin/python -m auvsim campaign --runs 1000 --seed 1 --no-progress \
    --realistic --ahrs --out out/campaign-ahrs
PYTHONPATH=python .venv/bin/python -m auvsim seabed-campaign --runs 200 --seed 1 --no-progress
PYTHONPATH=python .venv/bin/python -m auvsim.follower_limits scenarios
PYTHONPATH=python .venv/bin/python -m auvsim.flyable --jobs 2
