#!/usr/bin/env bash
# The full crash rounds (docs/reliability.md): 50 kill -9 at random moments while 100 sessions
# stream into one pdr-server on SQLite, each followed by a restart and the checks of
# CrashRounds.* (acknowledged samples stored once, every session resumes, final trajectories
# equal to an uninterrupted run's within 1e-6 m). ctest runs the same test with 5 rounds.
#   tests/reliability/crash_rounds.sh [ROUNDS] [SESSIONS] [SEED]
# A seed reruns the same kill moments (the sessions' progress between them still depends on
# the machine). Takes a few minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
rounds=${1:-50}
sessions=${2:-100}
seed=${3:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}
cmake --preset dev >/dev/null
cmake --build --preset dev -j "$(nproc)" --target pdr_integration_tests pdr-server
start=$(date +%s)
PDR_CRASH_ROUNDS=$rounds PDR_CRASH_SESSIONS=$sessions PDR_CRASH_SEED=$seed \
  build/dev/tests/integration/pdr_integration_tests --gtest_filter='CrashRounds.*'
echo "crash_rounds.sh: $rounds rounds, $sessions sessions, seed $seed, $(( $(date +%s) - start )) s"
