#!/usr/bin/env bash
# Installs the Debian packages quadremesh needs (when missing), configures and builds Release into build/.
# Used by tools/run.sh and tools/test.sh; safe to run again.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
packages=(build-essential cmake libopenmesh-dev libeigen3-dev libsuitesparse-dev libcgal-dev libgmp-dev libmpfr-dev
          libosd-dev catch2 nlohmann-json3-dev libcli11-dev
          # OpenBLAS in place of the reference BLAS: CHOLMOD's supernodal factorizations and the
          # integer-grid map's many solves run at BLAS-3 speed (results are the same bit for bit).
          libopenblas0-pthread
          # tools/results.sh (the README's results table): JSON reading and peak memory.
          python3 time)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi
build_type=${BUILD_TYPE:-Release}
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE="$build_type" ${CMAKE_ARGS:-} >&2
cmake --build "$root/build" -j"$(nproc)" >&2
