#!/usr/bin/env bash
# Sets up (packages, Release build) and runs the main job: tools/run.sh [INPUT [OUTPUT]].
# Default input: data/fandisk.obj (quadremesh: the data/ mesh that gives the cleanest quads at
# ~2000 faces; the field-only branch keeps data/spot_lowres.obj); outputs go to out/ unless OUTPUT is given.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/tools/setup.sh"
if [ -x "$root/build/quadremesh" ]; then default=fandisk; else default=spot_lowres; fi
input=${1:-$root/data/$default.obj}
name=$(basename "${input%.*}")
mkdir -p "$root/out"
if [ -x "$root/build/quadremesh" ]; then
  output=${2:-$root/out/${name}_quads.obj}
  # QUADS: target quad count (default 2000). The small meshes of data/ hold only about 1 quad per
  # 10 triangles before the parameterization aliases; quadremesh warns beyond that.
  "$root/build/quadremesh" "$input" "$output" --faces "${QUADS:-2000}" --report "$root/out/${name}_report.json" \
    --preview "$root/out/${name}_preview.obj"
  echo "run: quad mesh written to $output, Catmull-Clark preview to $root/out/${name}_preview.obj," \
    "report to $root/out/${name}_report.json"
else
  output=${2:-$root/out/${name}.rawfield}
  "$root/build/nsymfield" "$input" --auto --field "$output" --report "$root/out/${name}_field.json" \
    --glyphs "$root/out/${name}_glyphs.obj"
  echo "run: field written to $output, report to $root/out/${name}_field.json, glyphs to $root/out/${name}_glyphs.obj"
fi
