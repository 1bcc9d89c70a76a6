#!/usr/bin/env bash
# Instructions per step of each benchmark workload, natively and through the
# C ABI of the packaged FMUs (and of the sonar and guidance models natively),
# by callgrind (stable on a shared machine where
# times are not): each workload runs at 1000 and 3000 steps and the
# difference is divided by 2000, so that loading, extraction and
# instantiation cancel. Prints a table with the C ABI / native ratios.
#
#   scripts/profile.sh            (after `cargo xtask package`)
#
# Needs valgrind (scripts/setup.sh installs it). With AUV_DIST=DIR the C ABI
# workloads load the FMUs in DIR instead of dist/ (e.g. a package built with
# line tables for callgrind_annotate:
# CARGO_PROFILE_RELEASE_STRIP=none CARGO_PROFILE_RELEASE_DEBUG=line-tables-only
# cargo xtask package --out DIR).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "valgrind is missing (scripts/setup.sh installs it)" >&2; exit 1; }
[ -f dist/AuvPlant.fmu ] && [ -f dist/AuvController.fmu ] || { echo "run cargo xtask package first" >&2; exit 1; }
cargo build --release --quiet -p auv-bench --example profile
bin=target/release/examples/profile
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

per_step() {
    local w=$1 n ir=()
    for n in 1000 3000; do
        valgrind --tool=callgrind --callgrind-out-file="$work/$w.$n" "$bin" "$w" "$n" \
            >"$work/$w.$n.out" 2>"$work/$w.$n.err"
        ir+=("$(grep -o 'Collected : [0-9]*' "$work/$w.$n.err" | grep -o '[0-9]*$')")
    done
    echo $(( (ir[1] - ir[0]) / 2000 ))
}

echo "| workload | native [Ir/step] | C ABI [Ir/step] | C ABI / native |"
echo "|---|---|---|---|"
for w in plant controller loop; do
    native=$(per_step "native-$w")
    abi=$(per_step "abi-$w")
    ratio=$(awk -v a="$abi" -v b="$native" 'BEGIN { printf "%.3f", a / b }')
    echo "| $w | $native | $abi | $ratio |"
done
echo
echo "plant: one 10 ms doStep; controller: set u, z, doStep, get F_P, delta on the"
echo "recorded closed-loop measurements; loop: both FMUs, four value exchanges per step"
echo
echo "| device model, native | Ir/step |"
echo "|---|---|"
for w in sonar guidance; do
    echo "| $w | $(per_step "native-$w") |"
done
echo
echo "sonar: the default AuvSonar model 5 m above the built-in seamount, 10 ms steps (a ping"
echo "every tenth); guidance: the default AuvGuidance model over a flat seabed"
