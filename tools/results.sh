#!/usr/bin/env bash
# Measures quadremesh on meshes and prints the README's results table (markdown).
#   tools/results.sh [--faces N] MESH...        (needs build/quadremesh, python3, /usr/bin/time)
#   QR_BIN=other/quadremesh tools/results.sh ...  measures another build
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
faces=2000
bin=${QR_BIN:-$root/build/quadremesh}
if [ "${1:-}" = "--faces" ]; then faces=$2; shift 2; fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "| mesh | faces after conditioning | χ in→out | target | quads | other faces | irregular vertices | field singularities | Hausdorff % diag | corner angle p1/p99 | time s | CPU s | peak MiB |"
echo "|---|---:|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|"
for mesh in "$@"; do
  name=$(basename "${mesh%.*}")
  if ! /usr/bin/time -f "%U %S %M" -o "$work/mem" "$bin" "$mesh" "$work/$name.obj" --faces "$faces" \
      --report "$work/$name.json" --quiet > /dev/null 2> "$work/err"; then
    echo "| $name | | | $faces | failed: $(tail -1 "$work/err" | cut -c1-120) | | | | | | | | |"
    continue
  fi
  python3 - "$work/$name.json" "$name" "$faces" $(tail -1 "$work/mem") <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
fc = r["faces_by_size"]
quads = int(fc.get("4", 0)); other = sum(int(v) for k, v in fc.items() if k != "4")
t = r["topology"]; q = r["quad_metrics"]["corner_angle_deg"]
inp = r.get("param", {}).get("faces", "")
print(f"| {sys.argv[2]} | {inp} | {t['input']['euler']}→{t['output']['euler']} | {sys.argv[3]} | {quads} | {other} | "
      f"{r['irregular_vertices']['interior'] + r['irregular_vertices']['border']} | {len(r['singularities'])} | "
      f"{r['distances_percent_of_diagonal']['hausdorff']:.2f} | {q['p01']:.0f}/{q['p99']:.0f} | {r['total_seconds']:.1f} | "
      f"{float(sys.argv[4]) + float(sys.argv[5]):.1f} | {int(sys.argv[6]) / 1024:.0f} |")
PY
done
