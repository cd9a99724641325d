#!/usr/bin/env bash
# Sets up (packages, Release build), runs every test, then the sanitizer step (tools/sanitize.sh:
# the input paths' tests and a bounded fuzz run under AddressSanitizer and UBSan, in build-asan/).
# The sanitizer step runs even when a Release test failed; the exit status is non-zero if either did.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/tools/setup.sh"
status=0
(cd "$root/build" && ctest --output-on-failure -j"$(nproc)") || status=1
"$root/tools/sanitize.sh" || status=1
exit $status
