#!/usr/bin/env bash
# A like-for-like sample-efficiency comparison (docs/results/README.md): every arm on the same
# environment gets the same number of environments, the same evaluation schedule (a
# deterministic evaluation of 10 episodes every EVAL_EVERY real steps, Gymnasium's time limits),
# the same real-step budget and the same seeds. Runs go JOBS at a time, one torch thread each.
#
#   bench/sample_efficiency/run.sh ENV OUT [SEEDS] [JOBS]
#     ENV    pendulum | cartpole | acrobot (the arms and the shared settings: arms/ENV.txt)
#     OUT    output directory: OUT/LABEL/seed-S/ per run, OUT/times.txt the wall/CPU seconds
#     SEEDS  comma-separated (default 0,1,2,3,4)
#
# Then: bench/sample_efficiency/summarize.sh OUT THRESHOLD  (steps to threshold, median, spread)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
env=$1; out=$2; seeds=${3:-0,1,2,3,4}; jobs=${4:-2}
bin=${ATHLETES:-$here/../../build/bin/athletes}
arms=$here/arms/$env.txt
[ -f "$arms" ] || { echo "no arms for $env: $arms" >&2; exit 2; }
mkdir -p "$out"
shared=$(grep '^shared ' "$arms" | cut -d' ' -f2-)
list=$(mktemp)
# Seed-major order: should the session end early, every arm has the same seeds done.
for s in ${seeds//,/ }; do
  grep -v '^#' "$arms" | grep -v '^shared ' | grep -v '^$' | while read -r label config overrides; do
    # Done before: keep it (an interrupted run writes a summary too, and is run again).
    grep -qs '"interrupted": 0' "$out/$label/seed-$s/summary.json" && continue
    echo "$label $s $config $shared $overrides"
  done
done > "$list"
export bin out
run_one() {
  set -- $1
  local label=$1 seed=$2 config=$3; shift 3
  local dir=$out/$label/seed-$seed
  rm -rf "$dir"; mkdir -p "$(dirname "$dir")"
  local start=$(date +%s.%N)
  /usr/bin/time -f "%U %S %M" -o "$dir.time" "$bin" train "$config" "$@" seed="$seed" runner.progress_bar=false \
      --run-dir "$dir" > "$dir.log" 2>&1 || { echo "FAILED $label seed $seed (see $dir.log)"; return 0; }
  local end=$(date +%s.%N)
  read -r user sys rss < "$dir.time"
  printf '%s %s wall %.1f cpu %.1f peak_mb %d\n' "$label" "$seed" "$(echo "$end - $start" | bc)" "$(echo "$user + $sys" | bc)" $((rss / 1024)) >> "$out/times.txt"
}
export -f run_one
xargs -a "$list" -P "$jobs" -I{} bash -c 'run_one "$@"' _ {}
rm -f "$list"
