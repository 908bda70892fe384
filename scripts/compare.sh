#!/usr/bin/env bash
# Times tessera's stages against the Python tools on the same inputs (see scripts/compare_python.py).
# Needs the venv that scripts/test.sh creates (.venv).
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-target/compare}"
cargo run --release --quiet --example compare -- "$out" > /dev/null
.venv/bin/python scripts/compare_python.py "$out"
