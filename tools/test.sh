#!/usr/bin/env bash
# Sets up (packages, Release build), runs every test, then the sanitizer step (tools/sanitize.sh:
# the input paths' tests and a bounded fuzz run under AddressSanitizer and UBSan, in build-asan/).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/tools/setup.sh"
(cd "$root/build" && ctest --output-on-failure -j"$(nproc)")
"$root/tools/sanitize.sh"
