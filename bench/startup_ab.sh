#!/usr/bin/env bash
# Start-up cost A/B: runs `BINARY --help` of two builds alternately N times (a noisy neighbour
# hits both alike) and prints the median wall and CPU (user + system) seconds of each.
# Usage: bench/startup_ab.sh OLD/bin/athletes NEW/bin/athletes [N=9]
set -euo pipefail
a=$1 b=$2 n=${3:-9}
times=$(mktemp)
trap 'rm -f "$times"' EXIT
for _ in $(seq "$n"); do
  for bin in "$a" "$b"; do
    /usr/bin/time -f "$bin %e %U %S" "$bin" --help > /dev/null 2>> "$times"
  done
done
for bin in "$a" "$b"; do
  wall=$(grep "^$bin " "$times" | awk '{print $2}' | sort -n | sed -n "$(( (n + 1) / 2 ))p")
  cpu=$(grep "^$bin " "$times" | awk '{print $3 + $4}' | sort -n | sed -n "$(( (n + 1) / 2 ))p")
  echo "$bin: median wall $wall s, CPU $cpu s ($n runs)"
done
