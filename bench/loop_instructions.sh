#!/usr/bin/env bash
# Instructions the control loop adds per physics substep, beside MuJoCo's own:
# examples/loop_instructions.rs under valgrind's callgrind, once through the
# loop and once bare. Unlike times, the counts repeat exactly from run to run.
# Needs valgrind (Debian package valgrind) and the Rust build (scripts/setup.sh).
#
#     bench/loop_instructions.sh [MODEL...]    (default: all four models)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --example loop_instructions
exe=target/release/examples/loop_instructions
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
count() { # mode model -> instructions inside timed_<mode>
  if ! valgrind --tool=callgrind --callgrind-out-file="$out/cg" \
    --toggle-collect="loop_instructions::timed_$1" "$exe" "$1" "$2" >"$out/substeps" 2>"$out/log"; then
    grep -v '^==' "$out/log" >&2
    exit 1
  fi
  grep -o 'Collected : [0-9]*' "$out/log" | grep -o '[0-9]*$'
}
printf '%-20s %12s %12s %8s\n' model "loop/substep" "bare/substep" overhead
models=("$@")
[ ${#models[@]} -gt 0 ] || models=(arm7 arm7_tabletop mobile_base mobile_manipulator)
for m in "${models[@]}"; do
  loop=$(count loop "$m")
  bare=$(count bare "$m")
  substeps=$(cat "$out/substeps")
  awk -v m="$m" -v l="$loop" -v b="$bare" -v s="$substeps" 'BEGIN {
    printf "%-20s %12d %12d %+7.2f%%\n", m, (l - b) / s, b / s, 100 * (l - b) / b }'
done
