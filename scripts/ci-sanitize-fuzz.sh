#!/usr/bin/env bash
# CI stage 2: the unit tests of the core, protocol, health, HAL and daemon under ASan+UBSan (g++), then every
# libFuzzer target (clang) for a bounded time. Both build only the targets they run.
#   DRIFTWATCH_FUZZ_SECONDS (default 15) per fuzz target.
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
jobs="$(nproc 2>/dev/null || echo 2)"
asan="$top/build/ci-asan"
fuzz="$top/build/ci-fuzz"
asan_targets=(test_sf_estimator test_wide_int test_health test_hal test_daemon_config test_monitor protocol_tests feed_tests stats_tests)

echo "== ASan+UBSan unit tests: ${asan_targets[*]}"
cmake -S "$top" -B "$asan" -DCMAKE_BUILD_TYPE=Debug -DDRIFTWATCH_SANITIZE=ON -DDRIFTWATCH_BENCH=OFF >/dev/null
cmake --build "$asan" -j "$jobs" --target "${asan_targets[@]}"
# The tests of those executables: the others are not built (their Catch2 placeholders are excluded).
ctest --test-dir "$asan" --no-tests=error -j "$jobs" -E "_NOT_BUILT" -LE vcan --output-on-failure

echo "== libFuzzer targets, ${DRIFTWATCH_FUZZ_SECONDS:-15} s each"
CC=clang CXX=clang++ cmake -S "$top" -B "$fuzz" -DDRIFTWATCH_FUZZ=ON -DDRIFTWATCH_BENCH=OFF -DDRIFTWATCH_TESTS=OFF \
  -DDRIFTWATCH_FUZZ_SECONDS="${DRIFTWATCH_FUZZ_SECONDS:-15}" >/dev/null
cmake --build "$fuzz" -j "$jobs" --target fuzz_frames fuzz_candump fuzz_config fuzz_state fuzz_state_validator fuzz_monitor fuzz_reader
ctest --test-dir "$fuzz" -L fuzz --no-tests=error --output-on-failure
