#!/usr/bin/env bash
# Ablations (the shape of the paper's Tables F and G) over the primary tasks, 10 trials each.
# Usage: bash benchmarks/ablations.sh [OUT_DIR] [WORKERS]   (writes eval JSON files, then one table)
# PERCEPTION=realistic measures it under realistic perception (default: oracle, as published).
set -euo pipefail
out=${1:-docs/results/ablations}
workers=${2:-2}
specs=(specs/pouring.yaml specs/handover.yaml specs/inserting.yaml specs/pressing.yaml specs/unscrew.yaml specs/plugpen.yaml)
disturbed=(specs/pouring.yaml specs/handover.yaml specs/inserting.yaml specs/pressing.yaml specs/plugpen.yaml)
mkdir -p "$out"
run() { local name=$1; shift; vlbc eval "$@" --trials 10 --workers "$workers" --perception "${PERCEPTION:-oracle}" --json "$out/$name.json" >/dev/null; }
run full_id "${specs[@]}" --setting id
run n1_id "${specs[@]}" --setting id --n 1
run n2_id "${specs[@]}" --setting id --n 2
run n10_id "${specs[@]}" --setting id --n 10
run no_cc_id "${specs[@]}" --setting id --no-collision-compensation
run no_state_aware_id "${specs[@]}" --setting id --no-state-aware
run full_ood "${specs[@]}" --setting ood
run no_state_aware_ood "${specs[@]}" --setting ood --no-state-aware
# Eq. 9 matters where a tight demonstrated pre-grasp meets a larger novel object (inserting's wide cup)
run no_cc_ood "${specs[@]}" --setting ood --no-collision-compensation
run interference "${disturbed[@]}" --setting id --interference 1
run interference_no_closed_loop "${disturbed[@]}" --setting id --interference 1 --no-closed-loop
vlbc table "$out"/*.json --markdown "$out/tables.md" --csv "$out/episodes.csv"
