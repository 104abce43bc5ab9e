#!/usr/bin/env bash
# Runs one fuzz target for a given time: fuzz/run.sh TARGET SECONDS [libFuzzer args...]
# Needs nightly and cargo-fuzz (rustup toolchain install nightly; cargo install cargo-fuzz).
# New inputs go to fuzz/work/TARGET (ignored by git), the committed seeds in
# fuzz/corpus/TARGET are only read; crashes land in fuzz/artifacts/TARGET.
# The log, with libFuzzer's cov:/ft:/exec figures, is fuzz/work/TARGET.log.
set -euo pipefail
cd "$(dirname "$0")"
if [ $# -lt 2 ]; then
  echo "usage: $0 TARGET SECONDS [libFuzzer args...]" >&2
  echo "targets: $(ls fuzz_targets | sed 's/\.rs$//' | tr '\n' ' ')" >&2
  exit 2
fi
target=$1 seconds=$2
shift 2
[ -f "fuzz_targets/$target.rs" ] || { echo "no fuzz target '$target'" >&2; exit 2; }
export PATH="$HOME/.cargo/bin:$PATH"
mkdir -p "work/$target" "artifacts/$target"
dict=()
[ -f "dict/$target.dict" ] && dict=(-dict="dict/$target.dict")
# No sanitizer: the code is safe Rust, and panics, timeouts and RSS are what
# we hunt; one job, as the build machine is shared.
cargo +nightly fuzz run -s none -O "$target" "work/$target" "corpus/$target" -- \
  -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2048 -max_len=65536 \
  -print_final_stats=1 -artifact_prefix="artifacts/$target/" "${dict[@]}" "$@" \
  2>&1 | tee "work/$target.log"
