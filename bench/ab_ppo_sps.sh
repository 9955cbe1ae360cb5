#!/usr/bin/env bash
# PPO training speed of two builds side by side: runs each build's ppo_sps (one run of every config
# and path per call) alternately, ROUNDS times, and prints the medians of env steps per CPU second
# with the ratio B/A. Alternating makes a noisy neighbour hit both alike.
#   bench/ab_ppo_sps.sh OLD_BUILD_DIR NEW_BUILD_DIR [ROUNDS=5] [STEPS=40960]
set -euo pipefail
a=$1 b=$2 rounds=${3:-5} steps=${4:-40960}
out=$(mktemp -d)
for ((r = 0; r < rounds; r++)); do
  OPENBLAS_NUM_THREADS=1 "$a/bin/ppo_sps" "$steps" 1 | tail -n +2 | sed 's/^/A /' >> "$out/rows"
  OPENBLAS_NUM_THREADS=1 "$b/bin/ppo_sps" "$steps" 1 | tail -n +2 | sed 's/^/B /' >> "$out/rows"
done
python3 - "$out/rows" <<'PY'
import statistics, sys
runs = {}
for line in open(sys.argv[1]):
    f = line.split()
    runs.setdefault((f[1], f[2]), {}).setdefault(f[0], []).append(float(f[6]))  # steps/CPU-s
print(f"{'config':14} {'kernels':9} {'A steps/CPU-s':>14} {'B steps/CPU-s':>14} {'B/A':>6}   (medians of {len(next(iter(runs.values()))['A'])})")
for (config, kernels), v in runs.items():
    ma, mb = statistics.median(v['A']), statistics.median(v['B'])
    print(f"{config:14} {kernels:9} {ma:14.0f} {mb:14.0f} {mb / ma:6.3f}")
PY
rm -rf "$out"
