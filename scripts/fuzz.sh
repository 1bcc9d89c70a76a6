#!/usr/bin/env bash
# The dedicated call-sequence fuzzing campaign (docs/robustness.md): N random FMI call
# sequences per FMU (default 100000), checked against the state table by
# crates/fmi2-testkit/src/fuzz.rs, in release mode.
#
#   scripts/fuzz.sh [N] [SEED]
#
# CI runs the same test with the small default budget (300 per FMU) as part
# of `cargo test`. A failure prints the shrunk sequence and the seed.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cases="${1:-100000}"
seed="${2:-1592652562}"
for crate in fmu-plant fmu-controller fmu-thruster fmu-sensor fmu-sonar fmu-guidance; do
    echo "== $crate: $cases sequences, seed $seed"
    start=$(date +%s)
    FMI_FUZZ_CASES="$cases" FMI_FUZZ_SEED="$seed" \
        cargo test --release --quiet -p "$crate" --test fmi_boundary \
        call_sequences_agree_with_the_table -- --nocapture 2>&1 \
        | grep -E "call-sequence fuzzing|test result|panicked|minimal failing" 
    echo "   $(( $(date +%s) - start )) s"
done
