#!/usr/bin/env bash
# Instructions per step of each benchmark workload, natively and through the
# C ABI of the packaged FMUs, by callgrind (stable on a shared machine where
# times are not), against the budgets checked in to
# crates/auv-bench/budgets.csv. Each workload runs at 1000 and 3000 steps
# and the difference is divided by 2000, so that loading, extraction and
# instantiation cancel. Prints one table.
#
#   scripts/profile.sh [--check] [WORKLOAD...]   (after `cargo xtask package`)
#
# --check: exit 1 when a row costs more than 5 % over its budget, naming the
# row (scripts/test.sh runs it). WORKLOAD...: only these rows (default: every
# row of the budgets file). Raising a budget is a change of the budgets file
# with its reason in docs/performance.md.
#
# Needs valgrind (scripts/setup.sh installs it). AUV_DIST=DIR: the C ABI
# workloads load the FMUs in DIR instead of dist/ (e.g. a package built with
# line tables for callgrind_annotate:
# CARGO_PROFILE_RELEASE_STRIP=none CARGO_PROFILE_RELEASE_DEBUG=line-tables-only
# cargo xtask package --out DIR). AUV_PROFILE_BIN=FILE: run this build of
# the profile example instead of building it (the checker's own test).
set -euo pipefail
cd "$(dirname "$0")/.."
check=0
if [ "${1:-}" = "--check" ]; then check=1; shift; fi
case "${1:-}" in -h|--help) sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//'; exit 0;; esac
command -v valgrind >/dev/null || { echo "valgrind is missing (scripts/setup.sh installs it)" >&2; exit 1; }
budgets=crates/auv-bench/budgets.csv
rows=("$@")
if [ ${#rows[@]} -eq 0 ]; then
    mapfile -t rows < <(grep -v '^#' "$budgets" | cut -d, -f1)
fi
if printf '%s\n' "${rows[@]}" | grep -q '^abi-'; then
    [ -f dist/AuvPlant.fmu ] && [ -f dist/AuvController.fmu ] || { echo "run cargo xtask package first" >&2; exit 1; }
fi
bin=${AUV_PROFILE_BIN:-}
if [ -z "$bin" ]; then
    cargo build --release --quiet -p auv-bench --example profile
    bin=target/release/examples/profile
fi
if printf '%s\n' "${rows[@]}" | grep -q '^abi-vehicle$'; then
    cargo build --release --quiet -p auv-bench --bin auv-master
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The six-FMU workload runs the bottom-flat scenario (python -m auvsim
# describe: the scenario's own system, recording plant.z only) in the native
# master, target/release/auv-master, which makes the fmpy master's calls.
command_for() {
    local w=$1 n=$2
    if [ "$w" = abi-vehicle ]; then
        [ -x .venv/bin/python ] || { echo "abi-vehicle needs .venv (scripts/setup.sh)" >&2; return 1; }
        PYTHONPATH=python .venv/bin/python -m auvsim describe bottom-flat --stop $((n / 100)) \
            --record plant.z --dist "${AUV_DIST:-dist}" >"$work/vehicle.$n.json"
        echo target/release/auv-master "$work/vehicle.$n.json" "$work/vehicle.$n.npy"
    else
        echo "$bin" "$w" "$n"
    fi
}

per_step() {
    local w=$1 n ir=() cmd
    for n in 1000 3000; do
        cmd=$(command_for "$w" "$n") || return 1
        # shellcheck disable=SC2086 # the command's words (no spaces in them)
        valgrind --tool=callgrind --callgrind-out-file="$work/$w.$n" $cmd \
            >"$work/$w.$n.out" 2>"$work/$w.$n.err" || { cat "$work/$w.$n.err" >&2; return 1; }
        ir+=("$(grep -o 'Collected : [0-9]*' "$work/$w.$n.err" | grep -o '[0-9]*$')")
    done
    echo $(( (ir[1] - ir[0]) / 2000 ))
}

echo "| workload | setting | Ir/step | budget | over budget |"
echo "|---|---|---|---|---|"
over=()
for w in "${rows[@]}"; do
    line=$(grep "^$w," "$budgets") || { echo "no budget for workload $w in $budgets" >&2; exit 2; }
    budget=$(echo "$line" | cut -d, -f2 | tr -d ' ')
    setting=$(echo "$line" | cut -d, -f3- | sed 's/^ *//')
    ir=$(per_step "$w")
    pct=$(awk -v a="$ir" -v b="$budget" 'BEGIN { printf "%+.1f %%", 100 * (a / b - 1) }')
    echo "| $w | $setting | $ir | $budget | $pct |"
    if awk -v a="$ir" -v b="$budget" 'BEGIN { exit !(a > 1.05 * b) }'; then
        over+=("$w: $ir instructions per step against a budget of $budget ($pct)")
    fi
done
echo
echo "The difference of 1000 and 3000 steps over 2000 (callgrind, 10 ms steps; budgets:"
echo "$budgets, 5 % allowed). native: the Rust model; abi: the packaged FMU through fmi2DoStep;"
echo "abi-vehicle: the six FMUs of bottom-flat in the native master (auv-master)."
if [ ${#over[@]} -gt 0 ]; then
    echo
    for o in "${over[@]}"; do echo "OVER BUDGET: $o"; done
    [ $check -eq 1 ] && exit 1
fi
exit 0
