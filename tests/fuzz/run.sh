#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz, MYOFLOW_FUZZ=ON, clang, ASan + UBSan) in their own
# build directory and runs each for a bounded time from its seed corpus; fails on any finding.
#
#   tests/fuzz/run.sh <seconds-per-target> [target...]     e.g. tests/fuzz/run.sh 10
#
# Environment: MYOFLOW_FUZZ_BUILD (default <repo>/build-fuzz), MYOFLOW_FUZZ_JOBS (build jobs, 2),
# MYOFLOW_FUZZ_WORK (default <build>/fuzz-work: the grown corpora and any crash-* input).
# A finding leaves its input as <work>/<target>/crash-*|leak-*|oom-*|timeout-*; reproduce with
# <build>/fuzz/fuzz-<target> <that file>, then make it a regression test (tests/data/fuzz-regressions/).
set -euo pipefail

seconds=${1:?usage: tests/fuzz/run.sh <seconds-per-target> [target...]}
shift
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
build=${MYOFLOW_FUZZ_BUILD:-$repo/build-fuzz}
jobs=${MYOFLOW_FUZZ_JOBS:-2}
work=${MYOFLOW_FUZZ_WORK:-$build/fuzz-work}
all=(csv dataset_3dc kanoga npy bundle uri model_file session_store graph record)
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || targets=("${all[@]}")

command -v clang++ >/dev/null || { echo "fuzz: clang++ is missing: run deploy/install-deps.sh" >&2; exit 1; }
if [[ ! -f $build/CMakeCache.txt ]]; then
  # -O1 with assertions on: the usual trade between speed and what the sanitizers see.
  CC=clang CXX=clang++ cmake -S "$repo" -B "$build" -DMYOFLOW_FUZZ=ON -DMYOFLOW_BUILD_TESTS=OFF \
    -DMYOFLOW_BUILD_BENCH=OFF -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1" -DCMAKE_C_FLAGS_DEBUG="-O1" >/dev/null
fi
cmake --build "$build" -j"$jobs" --target "${targets[@]/#/fuzz-}"

failed=()
for t in "${targets[@]}"; do
  mkdir -p "$work/$t"
  # The grown corpus lives in the work folder; the committed seeds are read, never written.
  # -rss_limit_mb: any input that makes a parser take more than 2 GiB is a finding (a size field
  # trusted before it was checked against the bytes there are).
  # Sanitizer findings abort so that libFuzzer keeps the input.
  echo "fuzz: $t for ${seconds} s"
  # MYOFLOW_LOG=error: the store's warnings on every torn input would fill the log.
  if ! MYOFLOW_LOG=error ASAN_OPTIONS=abort_on_error=1:detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      "$build/fuzz/fuzz-$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$work/$t/" -close_fd_mask=1 "$work/$t" "$here/corpus/$t" \
      >"$work/$t.log" 2>&1; then
    failed+=("$t")
    echo "fuzz: $t FAILED; see $work/$t.log and $work/$t/crash-* (or oom-*, timeout-*, leak-*)" >&2
    tail -n 40 "$work/$t.log" >&2
  fi
  grep -E '^stat::(number_of_executed_units|peak_rss_mb)|cov: ' "$work/$t.log" | tail -n 3 | sed "s/^/fuzz: $t: /"
done
if [[ ${#failed[@]} -gt 0 ]]; then
  echo "fuzz: findings in: ${failed[*]}" >&2
  exit 1
fi
echo "fuzz: no finding in ${targets[*]} (${seconds} s each)"
