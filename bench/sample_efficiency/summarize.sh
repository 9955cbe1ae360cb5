#!/usr/bin/env bash
# Steps to threshold per arm: the first evaluation whose mean return reaches THRESHOLD, per seed,
# with the median and range over seeds (a seed that never reaches it counts as "never", and the
# median is then taken with it as +inf), and the final evaluation (of the last policy): how many
# seeds end at or above the threshold, its median and range, mean and spread.
# The final scheduled evaluation has the runs' evaluation episodes (10 in the arms files): on
# Pendulum its mean moves by ~40 between two evaluations of one policy. So the last policy is
# evaluated again over FINAL_EPISODES episodes (default 100; 0: not), from the same start states
# for every arm and seed (`athletes eval --seed 12345`), and given beside.
#   [ATHLETES=…] [FINAL_EPISODES=100] bench/sample_efficiency/summarize.sh OUT THRESHOLD
set -euo pipefail
out=$1; threshold=$2
athletes=${ATHLETES:-$(dirname "$0")/../../build/bin/athletes}
episodes=${FINAL_EPISODES:-100}
[ -x "$athletes" ] || episodes=0
printf '| arm | reached | steps to threshold per seed | median | min–max | final ≥ threshold | final evaluation: median (min … max) | mean ± std |'
[ "$episodes" -gt 0 ] && printf ' last policy over %d episodes: ≥ threshold | median (min … max) |' "$episodes"
printf ' wall s / CPU s per run (median) |\n|---|---|---|---|---|---|---|---|'
[ "$episodes" -gt 0 ] && printf -- '---|---|'
printf -- '---|\n'
for arm in $(ls -d "$out"/*/ | xargs -n1 basename); do
  steps=(); finals=(); again=(); reached=0; n=0
  for run in $(ls -d "$out/$arm"/seed-*/ | sed 's:/$::' | sort -t- -k2 -n); do
    grep -qs '"interrupted": 0' "$run/summary.json" && [ -f "$run/metrics.csv" ] || continue  # finished runs only
    n=$((n + 1))
    read -r first final < <(awk -F, -v t="$threshold" '
      NR == 1 { for (i = 1; i <= NF; ++i) { if ($i == "env_steps") s = i; if ($i == "eval_return_mean") e = i }; next }
      $e != "" && $e != "nan" { last = $e; if (first == "" && $e + 0 >= t) first = $s }
      END { printf "%s %s\n", (first == "" ? "never" : first), last }' "$run/metrics.csv")
    steps+=("$first"); finals+=("$final")
    if [ "$episodes" -gt 0 ]; then
      again+=("$("$athletes" eval "$run" --episodes "$episodes" --seed 12345 --checkpoint last 2>&1 | sed -n 's/.*return \([-0-9.e+]*\) ±.*/\1/p' | tail -n 1 || true)")
    fi
    [ "$first" != never ] && reached=$((reached + 1))
  done
  [ "$n" -gt 0 ] || continue
  sorted=$(printf '%s\n' "${steps[@]}" | sed 's/never/999999999/' | sort -n)
  median=$(echo "$sorted" | awk '{a[NR] = $1} END { if (NR % 2) m = a[(NR + 1) / 2]; else if (a[NR / 2 + 1] >= 999999999) m = 999999999; else m = (a[NR / 2] + a[NR / 2 + 1]) / 2; print (m >= 999999999 ? "never" : m) }')
  range=$(echo "$sorted" | awk 'NR == 1 {lo = $1} {hi = $1} END { printf "%s–%s", (lo >= 999999999 ? "never" : lo), (hi >= 999999999 ? "never" : hi) }')
  final=$(printf '%s\n' "${finals[@]}" | awk '{s += $1; q += $1 * $1; n++} END { m = s / n; printf "%.0f ± %.0f", m, sqrt(q / n - m * m) }')
  held=$(printf '%s\n' "${finals[@]}" | awk -v t="$threshold" '$1 + 0 >= t {k++} END {printf "%d/%d", k, NR}')
  final_median=$(printf '%s\n' "${finals[@]}" | sort -g | awk '{a[NR] = $1} END { m = NR % 2 ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2; printf "%.0f (%.0f … %.0f)", m, a[1], a[NR] }')
  times=$( (grep "^$arm " "$out/times.txt" 2>/dev/null || true) | awk '{print $4, $6}' | sort -n | awk '{w[NR] = $1; c[NR] = $2} END { if (NR) printf "%.0f / %.0f", w[int((NR + 1) / 2)], c[int((NR + 1) / 2)] }')
  printf '| %s | %d/%d | %s | %s | %s | %s | %s | %s |' "$arm" "$reached" "$n" "${steps[*]}" "$median" "$range" "$held" "$final_median" "$final"
  if [ "$episodes" -gt 0 ]; then
    printf ' %s | %s |' "$(printf '%s\n' "${again[@]}" | awk -v t="$threshold" '$1 != "" && $1 + 0 >= t {k++} END {printf "%d/%d", k, NR}')" \
      "$(printf '%s\n' "${again[@]}" | sort -g | awk '{a[NR] = $1} END { m = NR % 2 ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2; printf "%.0f (%.0f … %.0f)", m, a[1], a[NR] }')"
  fi
  printf ' %s |\n' "$times"
done
