#!/usr/bin/env bash
# Copies what an experiment's report is made from — each finished run's config.yaml, metrics.csv
# and summary.json, and the folder's REPORT.md, summary.csv and curves — from an experiment folder
# into another (kilobytes a run, no checkpoints), so that a report can be kept with its records and
# written again, or merged with slices run elsewhere, long after the run folders are gone:
#   scripts/experiment_records.sh runs/fig4_7 docs/results/experiments/fig4_7
#   athletes experiment configs/experiments/fig4_7.yaml -o docs/results/experiments/fig4_7 --report-only
# A run that has not finished (no summary.json, or one that says interrupted) is left out.
set -euo pipefail
if [[ $# -ne 2 || ! -d "$1/runs" ]]; then
  echo "usage: $0 EXPERIMENT_DIR DEST (EXPERIMENT_DIR holds runs/ARM/ENV/seed-S/)" >&2
  exit 2
fi
src=$1 dest=$2
copied=0 skipped=0
while IFS= read -r -d '' summary; do
  run=$(dirname "$summary")
  if grep -Eq '"interrupted": *[1-9]' "$summary"; then
    skipped=$((skipped + 1))
    continue
  fi
  rel=${run#"$src"/}
  mkdir -p "$dest/$rel"
  for f in config.yaml metrics.csv summary.json; do
    [[ -f "$run/$f" ]] && cp "$run/$f" "$dest/$rel/$f"
  done
  copied=$((copied + 1))
done < <(find "$src/runs" -mindepth 4 -maxdepth 4 -name summary.json -print0 | sort -z)
for f in "$src"/REPORT.md "$src"/summary.csv "$src"/*.png; do
  [[ -f "$f" ]] && cp "$f" "$dest/"
done
note=""
((skipped > 0)) && note=" ($skipped unfinished left out)"
echo "copied the records of $copied finished runs into $dest$note"
