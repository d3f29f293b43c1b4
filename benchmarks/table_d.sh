#!/usr/bin/env bash
# Table D (issue 10): the six tasks the paper runs on both platforms, on P1 and on P2 from the
# same P1 demos (no new demo: `--robot p2`), ID, realistic perception; then, with ALOHA=1, the
# ALOHA-class column (`--robot aloha`).
# Usage: bash benchmarks/table_d.sh [OUT_DIR] [WORKERS] [TRIALS]
set -euo pipefail
out=${1:-docs/results/table_d}
workers=${2:-2}
trials=${3:-25}
specs=(specs/plugpen.yaml specs/inserting.yaml specs/unscrew.yaml specs/pouring.yaml specs/handover.yaml
  specs/unscrew_pouring.yaml)
robots=(p1 p2)
if [[ "${ALOHA:-0}" == 1 ]]; then robots+=(aloha); fi
mkdir -p "$out"
for robot in "${robots[@]}"; do
  vlbc eval "${specs[@]}" --robot "$robot" --trials "$trials" --setting id --method vlbiman \
    --workers "$workers" --quiet --json "$out/table_d_$robot.json" >/dev/null
done
files=(); for robot in "${robots[@]}"; do files+=("$out/table_d_$robot.json"); done
vlbc table "${files[@]}" --markdown "$out/tables.md" --csv "$out/episodes.csv"
