#!/usr/bin/env bash
# Interference as the paper defines it (one interference = every object of the task disturbed
# once) over the six primary tasks: the sweep K = 1..5 with the full method, and at K = 1 the
# ablations that isolate the closed loop: --grasp-retries 0 (no grasp retry, at K = 1 and K = 5),
# --no-repair (ground at each skill, never rebuild a running subtree or retry a grasp) and
# --no-closed-loop (perceive each object once). K = 0 is Table B's ID column.
# Usage: bash benchmarks/interference_sweep.sh [OUT_DIR] [WORKERS] [TRIALS]
set -euo pipefail
out=${1:-docs/results/interference}
workers=${2:-2}
trials=${3:-10}
specs=(specs/pouring.yaml specs/handover.yaml specs/inserting.yaml specs/pressing.yaml specs/unscrew.yaml specs/plugpen.yaml)
mkdir -p "$out"
run() { local name=$1; shift; vlbc eval "${specs[@]}" --setting id --trials "$trials" --workers "$workers" "$@" --json "$out/$name.json" >/dev/null; }
for k in 1 2 3 4 5; do run "k$k" --interference "$k"; done
run k1_no_retry --interference 1 --grasp-retries 0
run k5_no_retry --interference 5 --grasp-retries 0
run k1_no_repair --interference 1 --no-repair
run k1_no_closed_loop --interference 1 --no-closed-loop
vlbc table "$out"/*.json --markdown "$out/tables.md" --csv "$out/episodes.csv"
