#!/usr/bin/env bash
# The sanitizer part of the README's test command (called by cmake/build-and-test.sh): the unit
# and integration suites built and run under AddressSanitizer + UndefinedBehaviorSanitizer
# (preset ci-sanitize), and the server's concurrency tests under ThreadSanitizer (preset tsan).
# A sanitizer report fails the test that triggered it (the presets' *SAN_OPTIONS halt on the
# first one, in the test binary and in every pdr-server it starts). Prints the time of each step.
#   PDR_SANITIZERS="tsan asan"   which builds to run (default: tsan, what fits CI's time budget:
#                                the ASan build of both suites adds an estimated ~20 min on 2
#                                cores, docs/reliability.md)
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)
# Left out under ASan+UBSan: the browser test (node and Chromium, nothing of ours is
# instrumented in it). Under TSan only the tests where the server runs many connections,
# sessions and threads at once; the parsers and the estimator have no threads of their own.
asan_exclude='^browser_viewer$'
tsan_tests='(^|/)(FullSession|Resume|Live|Shutdown|SigtermUnderLoad|Limits|Durability|HostileStream|CrashRounds|Loadgen|Rest|Flood)\.'

step() {  # step NAME COMMAND...: runs it and prints its wall time
  local name=$1 start=$SECONDS
  shift
  "$@"
  echo "sanitize-and-test: $name took $((SECONDS - start)) s"
}

sanitizers=${PDR_SANITIZERS:-tsan}
if [[ " $sanitizers " == *" asan "* ]]; then
  step "ci-sanitize configure" cmake --preset ci-sanitize >/dev/null
  step "ci-sanitize build" cmake --build --preset ci-sanitize -j "$jobs" --target pdr_unit_tests pdr_integration_tests
  step "ci-sanitize tests" ctest --preset ci-sanitize -j "$jobs" -E "$asan_exclude"
else
  echo "sanitize-and-test: SKIPPING ASan+UBSan (PDR_SANITIZERS=\"$sanitizers\")"
fi
if [[ " $sanitizers " == *" tsan "* ]]; then
  step "tsan configure" cmake --preset tsan >/dev/null
  step "tsan build" cmake --build --preset tsan -j "$jobs" --target pdr_integration_tests
  step "tsan tests" ctest --preset tsan -j "$jobs" -R "$tsan_tests"
else
  echo "sanitize-and-test: SKIPPING TSan (PDR_SANITIZERS=\"$sanitizers\")"
fi
