#!/usr/bin/env bash
# The sanitizer step of tools/test.sh (run after the Release tests): builds in build-asan/, with
# AddressSanitizer and UndefinedBehaviorSanitizer at -O1 and assertions on (QR_SANITIZE in
# CMakeLists.txt, Debug), only what exercises the input paths, and runs it with every report fatal:
#   - test_field: the loader and the bad-input corpus, conditioning, the constraints parser, the
#     field and report files, and the field stages on small meshes;
#   - test_tools: nsymfield and quadremesh (sanitized themselves) end to end on small meshes, bad
#     input and usage errors;
#   - replay_fuzz_load_mesh, replay_fuzz_constraints: the libFuzzer targets of tools/fuzz on the
#     corpus tests/bad_inputs and tools/fuzz/seeds, then on mutations of it, for FUZZ_SECONDS (20)
#     each (tools/fuzz/replay.cpp; the input of a finding is left in build-asan/fuzz-last-input).
# test_param, test_remesh and bench are not built here.
#   tools/sanitize.sh            (after tools/setup.sh has installed the packages)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=$root/build-asan
fuzz_seconds=${FUZZ_SECONDS:-20}
start=$(date +%s)
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Debug -DQR_SANITIZE=ON -DCGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE=TRUE >&2
cmake --build "$build" -j"$(nproc)" --target test_field test_tools nsymfield quadremesh replay_fuzz_load_mesh \
  replay_fuzz_constraints >&2
echo "sanitize: built in $(($(date +%s) - start)) s" >&2

export ASAN_OPTIONS=halt_on_error=1:abort_on_error=0:detect_leaks=1:detect_stack_use_after_return=1:strict_string_checks=1:check_initialization_order=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
# Every step runs (a failure in one does not hide a finding in the next); the failed ones are listed.
failed=()
step() {
  local name=$1
  shift
  local t=$(date +%s)
  "$@" || failed+=("$name")
  echo "sanitize: $name $(($(date +%s) - t)) s" >&2
}
step test_field "$build/tests/test_field"
step test_tools "$build/tests/test_tools" "~[slow]"  # [slow]: seconds in Release, minutes sanitized
step replay_fuzz_load_mesh "$build/replay_fuzz_load_mesh" --format-byte "$fuzz_seconds" 1000000 60 \
  "$build/fuzz-last-input" "$root"/tests/bad_inputs/*
step replay_fuzz_constraints "$build/replay_fuzz_constraints" "$fuzz_seconds" 1000000 60 "$build/fuzz-last-input" \
  "$root"/tools/fuzz/seeds/*
if [ ${#failed[@]} -gt 0 ]; then
  echo "sanitize: FAILED: ${failed[*]} ($(($(date +%s) - start)) s in all)" >&2
  exit 1
fi
echo "sanitize: no finding, $(($(date +%s) - start)) s in all" >&2
