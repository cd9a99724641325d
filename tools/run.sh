#!/usr/bin/env bash
# Sets up (packages, Release build) and runs the main job: tools/run.sh [INPUT [OUTPUT]].
# Default input: data/spot_lowres.obj; outputs go to out/ unless OUTPUT is given.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/tools/setup.sh"
input=${1:-$root/data/spot_lowres.obj}
name=$(basename "${input%.*}")
mkdir -p "$root/out"
if [ -x "$root/build/quadremesh" ]; then
  output=${2:-$root/out/${name}_quads.obj}
  "$root/build/quadremesh" "$input" "$output" --report "$root/out/${name}_report.json"
  echo "run: quad mesh written to $output, report to $root/out/${name}_report.json"
else
  output=${2:-$root/out/${name}.rawfield}
  "$root/build/nsymfield" "$input" --auto --field "$output" --report "$root/out/${name}_field.json" \
    --glyphs "$root/out/${name}_glyphs.obj"
  echo "run: field written to $output, report to $root/out/${name}_field.json, glyphs to $root/out/${name}_glyphs.obj"
fi
