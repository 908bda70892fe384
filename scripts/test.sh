#!/usr/bin/env bash
# tessera's whole test suite: formatting, lints, unit + integration tests (including the checks
# against third-party tools, whose Python packages this script installs into .venv itself), and a
# build of the benchmarks. Fails, never skips, when something it needs cannot be installed.
set -euo pipefail
cd "$(dirname "$0")/.."

# Python oracle environment (pinned), created on first use.
VENV="${TESSERA_VENV:-$PWD/.venv}"
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c "import geomdl, trimesh, pymeshlab, pygltflib, numpy, Pynite, ezdxf, rtree" 2>/dev/null; then
  python3 -m venv "$VENV"
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r scripts/requirements.txt
fi
export TESSERA_PYTHON="$VENV/bin/python"

# Node tools (the Khronos glTF validator), pinned by tests/node/package-lock.json.
if [ ! -d tests/node/node_modules/gltf-validator ]; then
  npm ci --prefix tests/node --no-audit --no-fund
fi

cargo fmt --all -- --check
cargo clippy --all-targets --locked -- -D warnings
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
# The third-party test corpus (../shared/corpus, or TESSERA_CORPUS): its tests (every name holds
# `corpus_`) run when it is there; a public clone has none, and TESSERA_REQUIRE_CORPUS (CI) makes
# its absence a failure.
corpus="${TESSERA_CORPUS:-$PWD/../shared/corpus}"
skip=()
if [ -f "$corpus/README.md" ]; then
  echo "corpus: $corpus"
elif [ -n "${TESSERA_REQUIRE_CORPUS:-}" ]; then
  echo "error: the test corpus is required (TESSERA_REQUIRE_CORPUS) but not found at $corpus" >&2
  exit 1
else
  echo "corpus: not found at $corpus; the tests that read it (names with corpus_) are not run (set TESSERA_CORPUS to run them)"
  skip=(-- --skip corpus_)
fi
status=0
cargo test --locked --no-fail-fast "${skip[@]}" 2>&1 | tee "$log" || status=$?
cargo build --benches --locked || status=$?
# one closing line for the whole suite, printed when a test failed too
awk -v nocorpus="${#skip[@]}" '/^test result:/ {p += $4; f += $6; s += $12}
  END {print "tests: " p " passed, " f " failed" (nocorpus > 0 ? ", " s " not run (no corpus)" : "")}' "$log"
exit "$status"
