#!/usr/bin/env bash
# Times tessera's stages against the Python tools on the same inputs (see scripts/compare_python.py),
# in ROUNDS rounds (default 3) that alternate between the two sides, then sums the rounds up: this
# machine's noise comes in spells of minutes, and alternating keeps a spell from falling on one
# side only. Needs the venv that scripts/test.sh creates (.venv).
#
#     bash scripts/compare.sh [OUT_DIR]        ROUNDS=5 bash scripts/compare.sh
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-target/compare}"
rounds="${ROUNDS:-3}"
cargo build --release --quiet --example compare
for k in $(seq "$rounds"); do
  echo "round $k of $rounds"
  target/release/examples/compare "$out" > /dev/null
  .venv/bin/python scripts/compare_python.py "$out"
  cp "$out/rust.json" "$out/rust-$k.json"
  cp "$out/python.json" "$out/python-$k.json"
done
.venv/bin/python scripts/compare_python.py --summary "$out" "$rounds"
