#!/usr/bin/env bash
# Issue 30's budget: a rollout into a robomimic dataset against the same
# rollout into CSV traces, side by side in one run (the two alternate,
# ROUNDS times; medians of wall time). Needs the Rust build of this
# repository (scripts/setup.sh); not run by CI.
#
#     bench/dataset_vs_traces.sh [EPISODES] [STEPS] [ROUNDS]
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin mjcontrol
exec python3 bench/dataset_vs_traces.py "$@"
