#!/usr/bin/env bash
# Table B: the ten P1 tasks x ID/OOD x the full method and the open-loop replay, 25 trials
# (seeds 0-24), one eval JSON per task (so a long run keeps what it finished), then the table.
# Usage: bash benchmarks/table_b.sh [OUT_DIR] [WORKERS] [TRIALS] [extra vlbc eval flags...]
# TASKS="unscrew plugpen" bash benchmarks/table_b.sh ... measures only those tasks' rows.
# PERCEPTION=realistic (default: oracle, the table's published perception) and METHODS=vlbiman
# (default: vlbiman,replay; the replay never looks at the camera) choose the cells.
set -euo pipefail
out=${1:-docs/results/table_b}
workers=${2:-2}
trials=${3:-25}
shift $(( $# < 3 ? $# : 3 ))
all_tasks="pouring handover inserting pressing unscrew plugpen tool_use_funnel reorient_unscrew unscrew_pouring tool_use_scoop"
read -r -a tasks <<< "${TASKS:-$all_tasks}"
mkdir -p "$out"
for task in "${tasks[@]}"; do
  vlbc eval "specs/$task.yaml" --trials "$trials" --setting id,ood --method "${METHODS:-vlbiman,replay}" \
    --perception "${PERCEPTION:-oracle}" --workers "$workers" \
    "$@" --json "$out/$task.json" >/dev/null
done
vlbc table $(printf "$out/%s.json " "${tasks[@]}") --markdown "$out/tables.md" --csv "$out/episodes.csv"
