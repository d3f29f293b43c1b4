#!/usr/bin/env bash
# Interference as the paper defines it (one interference = every object of the task disturbed
# once) over the six primary tasks: the sweep K = 1..5 with the full method, and at K = 1 the
# ablations that isolate the closed loop: --grasp-retries 0 (no grasp retry, at K = 1 and K = 5),
# --no-repair (ground at each skill, never rebuild a running subtree or retry a grasp) and
# --no-closed-loop (perceive each object once). K = 0 is Table B's ID column.
# Usage: bash benchmarks/interference_sweep.sh [OUT_DIR] [WORKERS] [TRIALS]
# KS="1 3 5" and ROWS="k5_no_retry" (any of k1_no_retry k5_no_retry k1_no_repair k1_no_closed_loop)
# measure a subset.
# PERCEPTION=realistic measures it under realistic perception (default: oracle, as published).
set -euo pipefail
out=${1:-docs/results/interference}
workers=${2:-2}
trials=${3:-10}
specs=(specs/pouring.yaml specs/handover.yaml specs/inserting.yaml specs/pressing.yaml specs/unscrew.yaml specs/plugpen.yaml)
mkdir -p "$out"
run() { local name=$1; shift; vlbc eval "${specs[@]}" --setting id --trials "$trials" --workers "$workers" --perception "${PERCEPTION:-oracle}" "$@" --json "$out/$name.json" >/dev/null; }
read -r -a ks <<< "${KS-1 2 3 4 5}"
read -r -a rows <<< "${ROWS-k1_no_retry k5_no_retry k1_no_repair k1_no_closed_loop}"
for k in "${ks[@]}"; do run "k$k" --interference "$k"; done
for row in "${rows[@]}"; do
  case $row in
    k1_no_retry) run k1_no_retry --interference 1 --grasp-retries 0 ;;
    k5_no_retry) run k5_no_retry --interference 5 --grasp-retries 0 ;;
    k1_no_repair) run k1_no_repair --interference 1 --no-repair ;;
    k1_no_closed_loop) run k1_no_closed_loop --interference 1 --no-closed-loop ;;
    *) echo "unknown row $row" >&2; exit 2 ;;
  esac
done
vlbc table "$out"/*.json --markdown "$out/tables.md" --csv "$out/episodes.csv"
