#!/usr/bin/env bash
# Table B under realistic perception (SGBM stereo depth from P1's pair, segmenter errors):
# the ten tasks, ID and OOD, the full method. The open-loop replay never looks at the camera,
# so its cells are those of the oracle table (docs/results/table_b.json).
# Usage: bash benchmarks/perception_table.sh [OUT_DIR] [WORKERS] [TRIALS]
set -euo pipefail
out=${1:-docs/results/realistic}
workers=${2:-2}
trials=${3:-25}
mkdir -p "$out"
vlbc eval specs/pouring.yaml specs/handover.yaml specs/inserting.yaml specs/pressing.yaml specs/unscrew.yaml \
  specs/plugpen.yaml specs/tool_use_funnel.yaml specs/reorient_unscrew.yaml specs/unscrew_pouring.yaml \
  specs/tool_use_scoop.yaml --trials "$trials" --setting id,ood --method vlbiman --perception realistic \
  --workers "$workers" --json "$out/table_b_realistic.json" >/dev/null
vlbc table "$out/table_b_realistic.json" --markdown "$out/tables.md" --csv "$out/episodes.csv"
