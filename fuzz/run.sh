#!/usr/bin/env bash
# Builds every fuzz target on stable Rust with libFuzzer's coverage instrumentation (what
# `cargo fuzz build -s none` does) and runs each for SECONDS (default 10) from its corpus.
# Usage: fuzz/run.sh [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")"
secs=${1:-10}; shift || true
export RUSTFLAGS="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares --cfg fuzzing -Cdebug-assertions -Coverflow-checks"
cargo build --release --locked --bins --target x86_64-unknown-linux-gnu
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  mapfile -t targets < <(sed -n 's/^name = "\(.*\)"$/\1/p' Cargo.toml | grep -v obdkit-fuzz)
fi
for t in "${targets[@]}"; do
  mkdir -p "corpus/$t" "artifacts/$t"
  echo "--- fuzz $t for ${secs}s"
  "target/x86_64-unknown-linux-gnu/release/$t" -max_total_time="$secs" -print_final_stats=1 -artifact_prefix="artifacts/$t/" "corpus/$t" 2>&1 \
    | grep -E "^(stat::number_of_executed_runs|stat::peak_rss_mb)|ERROR|panicked|Done" || true
  if ls "artifacts/$t"/crash-* >/dev/null 2>&1; then echo "fuzz $t: CRASH"; exit 1; fi
done
echo "fuzz: all targets ran clean"
