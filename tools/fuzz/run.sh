#!/bin/sh
# Builds the libFuzzer targets with clang (-fsanitize=fuzzer,address,undefined) in build-fuzz/ and
# runs each for SECONDS (default 60) on a copy of the corpus tests/bad_inputs (meshes) or
# tools/fuzz/seeds (constraints JSON); new inputs land in build-fuzz/corpus-<target>/, crashes in
# build-fuzz/crash-*. Exits non-zero on a finding.
#   tools/fuzz/run.sh [seconds]
set -eu
seconds=${1:-60}
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$root/build-fuzz
command -v clang++ >/dev/null || { echo "run.sh: clang++ not found (apt-get install -y clang)" >&2; exit 2; }
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ -DQR_FUZZ=ON >/dev/null
cmake --build "$build" -j2 --target fuzz_load_mesh fuzz_constraints
status=0
for target in fuzz_load_mesh fuzz_constraints; do
  corpus=$build/corpus-$target
  mkdir -p "$corpus"
  if [ "$target" = fuzz_load_mesh ]; then
    # The first byte picks the extension (0 .obj, 1 .off, 2 .ply, 3 .stl): prefix each file.
    for f in "$root"/tests/bad_inputs/*; do
      case "$f" in *.obj) b=0 ;; *.off) b=1 ;; *.ply) b=2 ;; *.stl) b=3 ;; *) continue ;; esac
      { printf "\\$(printf %o $((48 + b)))"; cat "$f"; } >"$corpus/seed-$(basename "$f")"
    done
  else
    cp "$root"/tools/fuzz/seeds/*.json "$corpus"/
  fi
  echo "== $target, $seconds s" >&2
  (cd "$build" && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
     "./$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
     -print_final_stats=1 "$corpus") || status=1
done
exit $status
