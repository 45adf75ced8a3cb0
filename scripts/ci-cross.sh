#!/usr/bin/env bash
# Cross CI: configures the cross presets (CMakePresets.json), builds them and runs their tests:
#   aarch64, armhf  every target of the tree (tools, daemon, libraries, tests), then the tests under qemu-user
#                   through ctest; the golden-digest test (tests/cross) proves the estimates bit-identical to
#                   x86-64
#   cortex-m4       the fixed-point core and the bare-metal images (post-link heap/new/__cxa_* check), run
#                   under qemu-system-arm -M mps2-an386: the example, the golden digests, the whole monitor's
#                   output frames against the host's (monitor_cm4), the check's control
#   host, host-asan also accepted (scripts/test.sh already covers the host Release build in .ci/run)
# Usage: scripts/ci-cross.sh [preset ...]       (default: aarch64 armhf cortex-m4)
# Environment: DRIFTWATCH_CROSS_BUILD_ROOT (default <repo>/build; builds go to <root>/<preset>),
#   DRIFTWATCH_JOBS (default nproc), DRIFTWATCH_CROSS_LENIENT=1 (a target that does not build is reported
#   but does not fail the run; the tests that built still run), DRIFTWATCH_CROSS_FULL=1 (also run the tests
#   listed as "slow" in tests/cross/cross-skips.txt), DRIFTWATCH_CROSS_RUN="t1 t2 ..." (run only the tests of
#   these test targets; every target is built all the same).
# Needs scripts/setup.sh first (cross compilers, qemu, multiarch libraries via scripts/setup-cross.sh).
set -uo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
root="${DRIFTWATCH_CROSS_BUILD_ROOT:-$top/build}"
jobs="${DRIFTWATCH_JOBS:-$(nproc 2>/dev/null || echo 2)}"
skips="$top/tests/cross/cross-skips.txt"
presets=("$@")
[ ${#presets[@]} -gt 0 ] || presets=(aarch64 armhf cortex-m4)

failures=()
summary=()

if [ -n "${DRIFTWATCH_CROSS_TARGETS:-}" ]; then
  echo "scripts/ci-cross.sh: DRIFTWATCH_CROSS_TARGETS is not a setting: every target is built, and" \
    "DRIFTWATCH_CROSS_RUN=\"t1 t2 ...\" selects the test targets whose tests run" >&2
  exit 2
fi

# skip_entries <preset> <kind>: names listed for this preset (or "all") of kind label|slow.
skip_entries() {
  [ -f "$skips" ] || return 0
  awk -v p="$1" -v k="$2" '!/^[[:space:]]*(#|$)/ && ($1 == "all" || $1 == p) && $2 == k { print $3 }' "$skips"
}

# check_skips: every entry has a known kind (an entry this script would ignore is a mistake in the file).
check_skips() {
  [ -f "$skips" ] || return 0
  awk '!/^[[:space:]]*(#|$)/ && !(($1 == "all" || $1 == "aarch64" || $1 == "armhf") && ($2 == "label" || $2 == "slow") && NF >= 3) {
         printf "%s:%d: not \"<all|aarch64|armhf> <label|slow> <name> <why>\": %s\n", FILENAME, NR, $0; bad = 1 }
       END { exit bad }' "$skips"
}

# test_targets <dir>: the target of every test executable ctest knows (Catch2 registers a <target>_NOT_BUILT
# placeholder for a test executable that does not exist).
test_targets() {
  {
    ctest --test-dir "$1" -N 2>/dev/null | sed -nE 's/^ *Test +#[0-9]+: (.+)_NOT_BUILT(-[0-9a-f]+)?$/\1/p'
    ctest --test-dir "$1" --show-only=json-v1 2>/dev/null | python3 -c '
import json, os, sys
d = os.path.abspath(sys.argv[1]) + "/"
for t in json.load(sys.stdin).get("tests", []):
    for c in t.get("command") or []:
        if c.startswith(d):
            print(c.rsplit("/", 1)[-1])
' "$1" 2>/dev/null
  } | grep -v '_NOT_BUILT' | sort -u
}

# exclude_regex <dir> <target...>: a ctest -E regex for the placeholders and for every test whose executable
# is one of the given targets.
exclude_regex() {
  local dir="$1"
  shift
  ctest --test-dir "$dir" --show-only=json-v1 2>/dev/null | python3 -c '
import json, re, sys
skip = set(sys.argv[1:])
names = []
for t in json.load(sys.stdin).get("tests", []):
    cmd = t.get("command") or []
    if any(c.rsplit("/", 1)[-1] in skip for c in cmd):
        names.append("^" + re.sub(r"([][.*+?()^$|\\])", r"\\\1", t["name"]) + "$")
print("|".join(["_NOT_BUILT"] + names))
' "$@" 2>/dev/null || echo "_NOT_BUILT"
}

keep_going_flag() {
  if grep -q '^CMAKE_GENERATOR:INTERNAL=Ninja' "$1/CMakeCache.txt" 2>/dev/null; then echo "-k 0"; else echo "-k"; fi
}

run_linux() {
  local preset="$1" dir="$root/$1" log="$root/$1.log"
  local t0=$SECONDS
  echo "== $preset: configure ($dir)"
  if ! cmake --preset "$preset" -B "$dir" >"$log" 2>&1; then
    tail -n 30 "$log"
    failures+=("$preset: configure failed (log: $log)")
    return
  fi
  # Every test target is known after configuring (unbuilt ones by their placeholders).
  mapfile -t all_targets < <(test_targets "$dir")
  local unknown=()
  for t in ${DRIFTWATCH_CROSS_RUN:-}; do
    [[ " ${all_targets[*]} " == *" $t "* ]] || unknown+=("$t")
  done
  if [ ${#unknown[@]} -gt 0 ]; then
    failures+=("$preset: DRIFTWATCH_CROSS_RUN names what is not a test target: ${unknown[*]}")
    return
  fi
  echo "== $preset: build every target"
  # shellcheck disable=SC2046
  if ! cmake --build "$dir" -j "$jobs" -- $(keep_going_flag "$dir") >>"$log" 2>&1; then
    # make and ninja both name the failed object as .../CMakeFiles/<target>.dir/<source>.o
    local broken
    broken=$(grep -E '(\] Error [0-9]+$|^FAILED: )' "$log" | sed -nE 's@.*CMakeFiles/([^/]+)\.dir/.*@\1@p' | sort -u | tr '\n' ' ')
    echo "== $preset: targets that do not build: ${broken:-?}"
    grep -E 'error:' "$log" | head -n 40
    if [ "${DRIFTWATCH_CROSS_LENIENT:-0}" = "1" ]; then
      echo "   (DRIFTWATCH_CROSS_LENIENT=1: reported, not failed; the tests that built run)"
    else
      failures+=("$preset: targets do not build: ${broken:-see log} (log: $log)")
    fi
  fi
  local t_built=$SECONDS
  local no_run=()
  if [ "${DRIFTWATCH_CROSS_FULL:-0}" != "1" ]; then mapfile -t no_run < <(skip_entries "$preset" slow); fi
  # DRIFTWATCH_CROSS_RUN: only these test targets run (CI keeps the emulated test time short).
  if [ -n "${DRIFTWATCH_CROSS_RUN:-}" ]; then
    no_run=()
    for t in "${all_targets[@]}"; do
      [[ " ${DRIFTWATCH_CROSS_RUN} " == *" $t "* ]] || no_run+=("$t")
    done
  fi
  local run=()
  for t in "${all_targets[@]}"; do
    [[ " ${no_run[*]} " == *" $t "* ]] || run+=("$t")
  done
  mapfile -t skip_labels < <(skip_entries "$preset" label)
  local label_re=""
  if [ ${#skip_labels[@]} -gt 0 ]; then label_re="^($(IFS='|'; echo "${skip_labels[*]}"))\$"; fi
  echo "== $preset: ctest (under $(grep -oE 'qemu-[a-z0-9]+' "$dir/CMakeCache.txt" | head -n 1 || echo '?')):" \
    "the tests of ${#run[@]} of ${#all_targets[@]} test targets${label_re:+, without the labels $label_re}: ${run[*]}"
  local ctest_args=(--test-dir "$dir" --output-on-failure --no-tests=error -j "$jobs" -E "$(exclude_regex "$dir" "${no_run[@]}")")
  [ -z "$label_re" ] || ctest_args+=(-LE "$label_re")
  if ! ctest "${ctest_args[@]}"; then failures+=("$preset: tests failed"); fi
  summary+=("$preset: $((SECONDS - t0)) s (build $((t_built - t0)) s, tests $((SECONDS - t_built)) s)")
}

run_baremetal() {
  local preset="$1" dir="$root/$1" log="$root/$1.log"
  local t0=$SECONDS
  echo "== $preset: configure ($dir)"
  if ! cmake --preset "$preset" -B "$dir" >"$log" 2>&1; then
    tail -n 30 "$log"
    failures+=("$preset: configure failed (log: $log)")
    return
  fi
  echo "== $preset: build (core without HOSTED_ONLY folders, images, post-link image checks)"
  if ! cmake --build "$dir" -j "$jobs" >>"$log" 2>&1; then
    grep -E 'error|image check' "$log" | head -n 40
    failures+=("$preset: build or image check failed (log: $log)")
    return
  fi
  grep -E 'image check:|^ +[0-9]+\s+[0-9]+\s+[0-9]+\s+[0-9]+\s+[0-9a-f]+\s' "$log" | sed 's/^/   /'
  echo "== $preset: ctest (under qemu-system-arm -M mps2-an386 -icount shift=0)"
  if ! ctest --test-dir "$dir" --output-on-failure --no-tests=error; then failures+=("$preset: tests failed"); fi
  # The example's figures (state bytes per axis, instructions per sample) and the whole monitor's (state bytes
  # for 3 axes, instructions per sample of the pipeline, CPU share at 168 MHz).
  grep -E '^(state bytes|levels|per-sample|calibration|monitor on cortex-m4|whole pipeline|CPU at 168)' \
    "$dir/Testing/Temporary/LastTest.log" 2>/dev/null | sed 's/^/   /'
  summary+=("$preset: $((SECONDS - t0)) s")
}

mkdir -p "$root"
if ! check_skips; then exit 2; fi
for p in "${presets[@]}"; do
  case "$p" in
    cortex-m4) run_baremetal "$p" ;;
    aarch64 | armhf | host | host-asan) run_linux "$p" ;;
    *) failures+=("$p: unknown preset") ;;
  esac
done

echo "== cross summary: ${summary[*]:-nothing ran}"
if [ ${#failures[@]} -gt 0 ]; then
  printf '== FAILED: %s\n' "${failures[@]}"
  exit 1
fi
echo "== cross: all passed (${presets[*]})"
