#!/usr/bin/env bash
# Memory and thread checks of the packaged FMUs at the C boundary (issue
# "Hardening the FMI boundary", item "Memory and threads"), with the
# standalone C host tests/c/fmi_host.c:
#
#   scripts/memcheck.sh [CYCLES]        # default 10000 (or $MEMCHECK_CYCLES)
#
#   AuvController runs min(CYCLES, 1000) cycles (or
#   $MEMCHECK_CONTROLLER_CYCLES): each of its initialisations designs the
#   estimator (a 30 s covariance run-in, about 2 ms natively, 0.2 s under
#   memcheck), so 10,000 of its cycles alone would take 73 minutes.
#
#   1. `cycles` under valgrind memcheck, CYCLES times for each of the six
#      FMUs (AuvPlant, AuvController, AuvThruster, AuvDepthSensor, AuvSonar,
#      AuvGuidance):
#      Instantiate,
#      SetupExperiment, Enter/ExitInitializationMode, 10 DoStep, GetReal of
#      every Real output, FMU state get/serialise/de-serialise/set/free, a
#      refused DoStep (wrong currentCommunicationPoint -> fmi2Error), Reset,
#      the run again, Terminate, FreeInstance; then dlclose. Any memcheck
#      error or definitely/indirectly/possibly lost byte fails.
#   2. `pair` under memcheck: both FMUs in one process (RTLD_LOCAL, then
#      RTLD_GLOBAL), each handle resolving its own fmi2* functions, closed
#      loop for 30 s, both libraries unloaded.
#   3. `threads` natively: 8 instances stepped concurrently in 8 pthreads
#      (2000 steps, instance i with its first Real input = 1 + i/8) must be
#      bit-identical to the same runs done sequentially.
#   4. `threads` of AuvPlant under valgrind helgrind (8 x $MEMCHECK_HELGRIND_STEPS,
#      default 500): no reported race.
#      AuvController is NOT run under helgrind/drd: both report exactly one
#      race, a false positive in Rust's compiler_builtins, not in the FMU's
#      code: its libm `fma` (called by `cbrt` in the observer) dispatches
#      through a function pointer cached in a static AtomicPtr
#      (`select_once!`: `FUNC.load(Relaxed)` in `fma`, `FUNC.store(Relaxed)`
#      in `fma::initializer` on first use). Relaxed atomics are race-free in
#      the Rust/C11 memory model and compile to plain `mov`s on x86-64, which
#      helgrind and drd cannot tell from unsynchronised accesses. It is
#      skipped rather than suppressed; the native bit-identity check (3)
#      still covers it.
#
# The FMUs are taken from dist/; `cargo xtask package` runs first only if
# one of the four dist/*.fmu is missing (nothing is
# rebuilt otherwise). Needs gcc and valgrind (Debian: apt-get install
# valgrind). Prints a summary (cycles, wall time, errors, leaked bytes) and
# exits nonzero on any error, leak, mismatch or unexpected FMI status; on a
# failure the valgrind log is printed.
set -euo pipefail
export LC_ALL=C
cd "$(dirname "${BASH_SOURCE[0]}")/.."

cycles="${1:-${MEMCHECK_CYCLES:-10000}}"
helgrind_steps="${MEMCHECK_HELGRIND_STEPS:-500}"
controller_cycles="${MEMCHECK_CONTROLLER_CYCLES:-$((cycles < 1000 ? cycles : 1000))}"
case "$cycles" in '' | *[!0-9]* | 0) echo "memcheck: CYCLES must be a positive integer, got '$cycles'" >&2; exit 2 ;; esac

for tool in gcc valgrind; do
    if ! command -v "$tool" >/dev/null 2>&1; then
        echo "memcheck: $tool not found (Debian: apt-get install -y $tool)" >&2
        exit 2
    fi
done
if [ -x .venv/bin/python ]; then python=.venv/bin/python; else python=python3; fi

if [ ! -f dist/AuvPlant.fmu ] || [ ! -f dist/AuvController.fmu ] || [ ! -f dist/AuvThruster.fmu ] \
    || [ ! -f dist/AuvDepthSensor.fmu ] || [ ! -f dist/AuvSonar.fmu ] || [ ! -f dist/AuvGuidance.fmu ]; then
    echo "== dist/*.fmu missing: cargo xtask package"
    cargo xtask package
fi

work="$(mktemp -d "${TMPDIR:-/tmp}/memcheck.XXXXXX")"
trap 'rm -rf "$work"' EXIT

echo "== gcc tests/c/fmi_host.c"
gcc -O1 -g -Wall -Wextra -Werror -pthread -o "$work/fmi_host" tests/c/fmi_host.c -ldl

# Extract each FMU and print shell assignments from its modelDescription.xml:
# the library, the GUID, every Real output VR, the first Real input VR, and
# the VRs of the closed-loop variables (by name).
describe() { # <fmu> <prefix>
    "$python" - "$1" "$work/$2" "$2" <<'PY'
import sys, zipfile, xml.etree.ElementTree as ET
fmu, dest, prefix = sys.argv[1:]
with zipfile.ZipFile(fmu) as z:
    z.extractall(dest)
md = ET.parse(f"{dest}/modelDescription.xml").getroot()
mid = md.find("CoSimulation").get("modelIdentifier")
real = [(v.get("name"), v.get("causality"), v.get("valueReference"))
        for v in md.iter("ScalarVariable") if v.find("Real") is not None]
vr = {n: r for n, _, r in real}
outs = [r for _, c, r in real if c == "output"]
ins = [r for _, c, r in real if c == "input"]
print(f"{prefix}_so='{dest}/binaries/linux64/{mid}.so'")
print(f"{prefix}_guid='{md.get('guid')}'")
print(f"{prefix}_outs='{','.join(outs)}'")
print(f"{prefix}_in='{ins[0]}'")
if all(n in vr for n in ('F_P', 'delta', 'u', 'z')):
    print(f"{prefix}_loop='{','.join(vr[n] for n in ('F_P', 'delta', 'u', 'z'))}'")
PY
}
eval "$(describe dist/AuvPlant.fmu plant)"
eval "$(describe dist/AuvController.fmu controller)"
eval "$(describe dist/AuvThruster.fmu thruster)"
eval "$(describe dist/AuvDepthSensor.fmu sensor)"
eval "$(describe dist/AuvSonar.fmu sonar)"
eval "$(describe dist/AuvGuidance.fmu guidance)"
# The project's closed loop: plant (F_P, delta, u, z) <- controller order
# (u, z, F_P, delta); see python/auvsim/scenarios.py LOOP.
IFS=, read -r c_fp c_delta c_u c_z <<<"$controller_loop"
controller_pair="$c_u,$c_z,$c_fp,$c_delta"

memcheck=(valgrind --tool=memcheck --leak-check=full
          --show-leak-kinds=definite,indirect,possible
          --errors-for-leak-kinds=definite,indirect,possible
          --error-exitcode=1 --track-origins=yes --keep-debuginfo=yes)
thread_values="$(seq -s, 1 0.125 1.875)"

failures=0
summary=()
now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", b - a }'; }
# Fields of a valgrind log: errors, definitely/indirectly/possibly lost bytes.
vg_field() { # <log> <regex before the number>
    local v
    v="$(sed -nE "s/.*$2 ([0-9,]+) .*/\\1/p" "$1" | tail -1 | tr -d ,)"
    echo "${v:-0}"
}

run() { # <label> <count> <valgrind tool: memcheck|helgrind|none> <fmi_host args...>
    local label="$1" count="$2" tool="$3"
    shift 3
    local log="$work/$label.vg.log" out="$work/$label.out" rc=0 t0 t1
    echo "== $label"
    t0="$(now)"
    case "$tool" in
        memcheck) "${memcheck[@]}" --log-file="$log" "$work/fmi_host" "$@" >"$out" 2>&1 || rc=$? ;;
        helgrind) valgrind --tool=helgrind --error-exitcode=1 --log-file="$log" \
                      "$work/fmi_host" "$@" >"$out" 2>&1 || rc=$? ;;
        none) : >"$log"; "$work/fmi_host" "$@" >"$out" 2>&1 || rc=$? ;;
    esac
    t1="$(now)"
    local errors definite indirect possible result
    errors="$(vg_field "$log" 'ERROR SUMMARY:')"
    definite="$(vg_field "$log" 'definitely lost:')"
    indirect="$(vg_field "$log" 'indirectly lost:')"
    possible="$(vg_field "$log" 'possibly lost:')"
    result="$(sed -n 's/^result=//p' "$out" | tail -1)"
    local ok=1
    [ "$rc" = 0 ] && [ "$result" = ok ] || ok=0
    [ "$errors" = 0 ] && [ "$definite" = 0 ] && [ "$indirect" = 0 ] && [ "$possible" = 0 ] || ok=0
    if [ "$tool" != none ] && ! grep -q 'ERROR SUMMARY: 0 errors' "$log"; then ok=0; fi
    if [ "$tool" = memcheck ] && ! grep -qE 'All heap blocks were freed|definitely lost: 0 bytes' "$log"; then ok=0; fi
    sed 's/^/   /' "$out"
    if [ "$tool" != none ]; then
        grep -E 'in use at exit|total heap usage|All heap blocks|lost:|ERROR SUMMARY' "$log" \
            | sed -E 's/^==[0-9]+== */   valgrind: /'
    fi
    if [ "$ok" = 1 ]; then
        status=ok
    else
        status=FAILED
        failures=$((failures + 1))
        echo "-- $label FAILED (exit $rc); valgrind log:" >&2
        cat "$log" >&2
    fi
    summary+=("$(printf '%-28s %8s %9s %7s %10s %10s %10s  %s' "$label" "$count" \
        "$(elapsed "$t0" "$t1")" "$errors" "$definite" "$indirect" "$possible" "$status")")
}

run "cycles AuvPlant" "$cycles" memcheck \
    cycles "$plant_so" "$plant_guid" "$cycles" "$plant_outs" "$plant_in=1.5"
run "cycles AuvController" "$controller_cycles" memcheck \
    cycles "$controller_so" "$controller_guid" "$controller_cycles" "$controller_outs" \
    "$controller_in=1.5"
run "cycles AuvThruster" "$cycles" memcheck \
    cycles "$thruster_so" "$thruster_guid" "$cycles" "$thruster_outs" "$thruster_in=12.0"
run "cycles AuvDepthSensor" "$cycles" memcheck \
    cycles "$sensor_so" "$sensor_guid" "$cycles" "$sensor_outs" "$sensor_in=12.0"
run "cycles AuvSonar" "$cycles" memcheck \
    cycles "$sonar_so" "$sonar_guid" "$cycles" "$sonar_outs" "$sonar_in=12.0"
run "cycles AuvGuidance" "$cycles" memcheck \
    cycles "$guidance_so" "$guidance_guid" "$cycles" "$guidance_outs" "$guidance_in=5.0"
run "pair (RTLD_LOCAL)" 3000 memcheck \
    --local pair "$plant_so" "$plant_guid" "$controller_so" "$controller_guid" 3000 \
    "$plant_loop" "$controller_pair"
run "pair (RTLD_GLOBAL)" 3000 memcheck \
    --global pair "$plant_so" "$plant_guid" "$controller_so" "$controller_guid" 3000 \
    "$plant_loop" "$controller_pair"
run "threads AuvPlant" 8x2000 none \
    threads "$plant_so" "$plant_guid" 8 2000 "$plant_outs" "$plant_in" "$thread_values"
run "threads AuvController" 8x2000 none \
    threads "$controller_so" "$controller_guid" 8 2000 "$controller_outs" "$controller_in" \
    "$thread_values"
run "threads AuvThruster" 8x2000 none \
    threads "$thruster_so" "$thruster_guid" 8 2000 "$thruster_outs" "$thruster_in" "$thread_values"
run "threads AuvDepthSensor" 8x2000 none \
    threads "$sensor_so" "$sensor_guid" 8 2000 "$sensor_outs" "$sensor_in" "$thread_values"
run "threads AuvSonar" 8x2000 none \
    threads "$sonar_so" "$sonar_guid" 8 2000 "$sonar_outs" "$sonar_in" "$thread_values"
run "threads AuvGuidance" 8x2000 none \
    threads "$guidance_so" "$guidance_guid" 8 2000 "$guidance_outs" "$guidance_in" "$thread_values"
run "helgrind threads AuvPlant" "8x$helgrind_steps" helgrind \
    threads "$plant_so" "$plant_guid" 8 "$helgrind_steps" "$plant_outs" "$plant_in" "$thread_values"
echo "== helgrind threads AuvController: skipped (compiler_builtins fma dispatch false positive, see the header)"

echo
echo "== summary (valgrind $(valgrind --version | sed 's/^valgrind-//'))"
printf '%-28s %8s %9s %7s %10s %10s %10s  %s\n' check count "wall [s]" errors \
    "definite B" "indirect B" "possible B" result
printf '%s\n' "${summary[@]}"
if [ "$failures" -ne 0 ]; then
    echo "memcheck: $failures check(s) FAILED" >&2
    exit 1
fi
echo "memcheck: all checks passed"
