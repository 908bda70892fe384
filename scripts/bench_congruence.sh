#!/usr/bin/env bash
# The congruence method end to end (the default `tessera panelize`) at growing sizes on a mesh
# fixture (fixtures/roof.obj) and a NURBS fixture (fixtures/saddle.json): wall time, peak memory,
# panels, types, deviation max, and the log-log slope of time against panels between successive
# sizes. Prints one Markdown table row per run (as in BENCHMARKS.md).
#
#   bash scripts/bench_congruence.sh                     # every size below
#   MESH="1000 500" NURBS="700" bash scripts/bench_congruence.sh
#   LIMIT=840 MESH=62 NURBS= bash scripts/bench_congruence.sh   # with --time-limit 840
#
# Edge lengths (mm) and the panels they give: roof.obj 1000 → 3.7k, 500 → 14.7k, 280 → 47k,
# 140 → 190k, 62 → 1M; saddle.json 700 → 3.1k, 310 → 16k, 170 → 53k, 85 → 210k, 38 → 1M.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked --quiet
MESH="${MESH-1000 500 280 140 62}"
NURBS="${NURBS-700 310 170 85 38}"
LIMIT="${LIMIT:-}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
echo "| input | edge (mm) | panels | types before | types after | deviation max (mm) | time (s) | peak memory (MB) | slope |"
echo "|---|---|---|---|---|---|---|---|---|"
run() {
  local input="$1" edges="$2" prev_panels="" prev_time=""
  for e in $edges; do
    local extra=()
    if [ -n "$LIMIT" ]; then extra=(--time-limit "$LIMIT"); fi
    /usr/bin/time -f "%e %M" -o "$out/time" target/release/tessera panelize "$input" -o "$out/run" \
      --edge-length "$e" --no-schedule --no-charts --no-heat-maps --no-glb --no-csv "${extra[@]}" 2> "$out/log" \
      || { cat "$out/log"; exit 1; }
    read -r secs kb < "$out/time"
    python3 - "$out/run/report.json" "$input" "$e" "$secs" "$kb" "$prev_panels" "$prev_time" <<'EOF' > "$out/row"
import json, math, sys
r = json.load(open(sys.argv[1]))
_, _, name, edge, secs, kb, pp, pt = sys.argv
secs, kb = float(secs), float(kb)
slope = ""
if pp:
    slope = "%.2f" % (math.log(secs / float(pt)) / math.log(r["panels"] / float(pp)))
c = r.get("congruence") or {}
limited = " (time limit reached)" if c.get("time_limit_reached") else ""
print("| %s | %s | %d | %d | %d%s | %.2f | %.1f | %.0f | %s |" % (
    name, edge, r["panels"], r["panel_types_before"], r["panel_types_after"], limited,
    r["deviation_mm"]["max"], secs, kb / 1024, slope))
EOF
    cat "$out/row"
    read -r prev_panels prev_time < <(python3 -c "import json;r=json.load(open('$out/run/report.json'));print(r['panels'], $secs)")
  done
}
run fixtures/roof.obj "$MESH"
run fixtures/saddle.json "$NURBS"
