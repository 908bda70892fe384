#!/usr/bin/env bash
# Runs tessera's fuzz targets (fuzz/, cargo-fuzz on a nightly toolchain).
#
#   bash scripts/fuzz.sh                 # every target for 60 s
#   SECONDS_EACH=600 bash scripts/fuzz.sh obj glb
#   RUNS=1000000 bash scripts/fuzz.sh obj  # a fixed number of executions instead of a time
#   MAX_LEN=16384 SECONDS_EACH=3600 bash scripts/fuzz.sh glb  # inputs capped at 16 KB
#   TRACE_COMPARES=0 RUNS=100000 bash scripts/fuzz.sh pipeline  # about twice the executions a second
#
# TRACE_COMPARES=0 builds without libFuzzer's comparison tracing, which takes about half the time
# of the whole-design targets (`pipeline`, `nurbs_structured`): more inputs a second for a long
# run, at the cost of coarser guidance toward inputs that pass a comparison.
#
# The targets are built once at the start and their binaries run directly, so the sources can
# be edited while it runs.
# Seeds come from fixtures/ and, when present, ../shared/corpus (or TESSERA_CORPUS), picked by
# file type for each byte-level target; they are linked into target/fuzz-seeds/TARGET, which is
# outside the repository's tracked files. What a target learns is kept in
# target/fuzz-corpus/TARGET between runs; a crash lands in fuzz/artifacts/TARGET (and fails the
# script); so does one in fuzz/regressions/TARGET, replayed first. Every run is capped at 2 GB
# of memory and 10 s per input (60 s for the whole-design targets, which the coverage
# instrumentation slows about fivefold). RUNS=0 replays the seeds once (what CI does).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT="$PWD"
ALL=(obj ply glb gltf nurbs_json cad_json config_toml gltf_structured nurbs_structured pipeline)
TARGETS=("$@")
[ ${#TARGETS[@]} -eq 0 ] && TARGETS=("${ALL[@]}")
SECONDS_EACH="${SECONDS_EACH:-60}"
CORPUS="${TESSERA_CORPUS:-$ROOT/../shared/corpus}"

command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked
# (SKIP_BUILD=1 runs the binaries an earlier run built)
trace=()
[ "${TRACE_COMPARES:-1}" = 0 ] && trace=(--no-trace-compares)
[ -n "${SKIP_BUILD:-}" ] || (cd fuzz && cargo +nightly fuzz build -O --sanitizer none "${trace[@]}")
BIN="$ROOT/fuzz/target/$(rustc +nightly -vV | sed -n 's/^host: //p')/release"

# the seed files of a target: by extension from fixtures/ and the corpus
seeds() {
  local target="$1" dir="$ROOT/target/fuzz-seeds/$1"
  rm -rf "$dir"
  mkdir -p "$dir"
  local pattern
  case "$target" in
    obj) pattern='*.obj' ;;
    ply) pattern='*.ply' ;;
    glb) pattern='*.glb' ;;
    gltf) pattern='*.gltf' ;;
    nurbs_json) pattern='*.json' ;;
    cad_json) pattern='*.cad.json' ;;
    config_toml) pattern='*.toml' ;;
    *) pattern='' ;;
  esac
  [ -z "$pattern" ] && return 0
  local roots=("$ROOT/fixtures" "$ROOT/tests" "$ROOT/fuzz/seeds")
  [ -d "$CORPUS" ] && roots+=("$CORPUS")
  local k=0
  while IFS= read -r -d '' f; do
    # only files under 1 MB: libFuzzer's inputs are small
    if [ "$(stat -c %s "$f")" -lt 1000000 ]; then
      ln -sf "$f" "$dir/$k-$(basename "$f")"
      k=$((k + 1))
    fi
  done < <(find "${roots[@]}" -type f -name "$pattern" -print0 | sort -z)
  if [ "$target" = config_toml ]; then
    # the default config as a seed, from whichever build the tests left (else a quick one)
    local bin
    for bin in "$ROOT/target/debug/tessera" "$ROOT/target/release/tessera" ""; do
      if [ -z "$bin" ]; then
        cargo run --quiet -- config --print-default > "$dir/default.toml"
      elif [ -x "$bin" ]; then
        "$bin" config --print-default > "$dir/default.toml"
        break
      fi
    done
  fi
}

status=0
for t in "${TARGETS[@]}"; do
  seeds "$t"
  mkdir -p "target/fuzz-corpus/$t"
  log="target/fuzz-$t.log"
  if [ -n "${RUNS:-}" ]; then limit=(-runs="$RUNS"); else limit=(-max_total_time="$SECONDS_EACH"); fi
  # the inputs earlier runs found crashing, kept in the repository, are replayed first
  [ -d "fuzz/regressions/$t" ] && for f in fuzz/regressions/"$t"/*; do ln -sf "$ROOT/$f" "target/fuzz-seeds/$t/"; done
  # a whole design run is slower under the coverage instrumentation (about 5× the plain build)
  case "$t" in pipeline | nurbs_structured) timeout=60 ;; *) timeout=10 ;; esac
  echo "fuzz $t: ${RUNS:-$SECONDS_EACH s} ..." >&2
  # (MAX_LEN=N caps an input's size: the large seeds, truncated, run faster)
  extra=()
  [ -n "${MAX_LEN:-}" ] && extra=(-max_len="$MAX_LEN")
  mkdir -p "fuzz/artifacts/$t"
  # the binaries built above, run directly: the sources may change meanwhile without a rebuild
  if "$BIN/$t" "${limit[@]}" "${extra[@]}" -rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout="$timeout" \
      -print_final_stats=1 -artifact_prefix="$ROOT/fuzz/artifacts/$t/" \
      "$ROOT/target/fuzz-corpus/$t" "$ROOT/target/fuzz-seeds/$t" > "$log" 2>&1; then
    runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo '?')
    echo "fuzz $t: ok, $runs executions" >&2
  else
    echo "fuzz $t: FAILED (see $log and fuzz/artifacts/$t)" >&2
    tail -30 "$log" >&2
    status=1
  fi
done
exit $status
