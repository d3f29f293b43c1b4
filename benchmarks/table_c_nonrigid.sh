#!/usr/bin/env bash
# Table C, non-rigid part (issue 11): fold the towel, coil the cable and zip the pen bag on P2,
# ID and OOD, the full method and the open-loop replay; then the full method under one
# interference (each object of the task disturbed once, at a seeded time). Realistic perception.
# Usage: bash benchmarks/table_c_nonrigid.sh [OUT_DIR] [WORKERS] [TRIALS]
set -euo pipefail
out=${1:-docs/results/table_c_nonrigid}
workers=${2:-2}
trials=${3:-25}
specs=(specs/fold_towel.yaml specs/coil_cable.yaml specs/zip_penbag.yaml)
mkdir -p "$out"
vlbc eval "${specs[@]}" --trials "$trials" --setting id,ood --method vlbiman,replay \
  --workers "$workers" --quiet --json "$out/table_c.json" >/dev/null
vlbc eval "${specs[@]}" --trials "$trials" --setting id,ood --method vlbiman --interference 1 \
  --workers "$workers" --quiet --json "$out/table_c_k1.json" >/dev/null
vlbc table "$out/table_c.json" "$out/table_c_k1.json" --markdown "$out/tables.md" --csv "$out/episodes.csv"
