#!/usr/bin/env bash
# Test success against env steps, one colour per group: thin lines for seeds, a thick line for the
# mean over the group's seeds (epochs that every seed reached).
#   bench/plot_runs.sh OUT.png "TITLE" "LABEL=RUN_DIR,RUN_DIR,..." ["LABEL=..." ...]
# Needs gnuplot (Debian: gnuplot-nox); the training itself does not.
set -euo pipefail
out=$1 title=$2
shift 2
command -v gnuplot >/dev/null || { echo "plot_runs.sh: gnuplot is not installed (apt-get install gnuplot-nox)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
plots=()
g=0
for group in "$@"; do
  g=$((g + 1))
  label=${group%%=*}
  IFS=, read -r -a dirs <<< "${group#*=}"
  k=0
  for d in "${dirs[@]}"; do
    k=$((k + 1))
    awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next } { print $c["env_steps"], $c["test_success_rate"] }' \
      "$d/progress.csv" > "$tmp/g${g}_s$k.dat"
    plots+=("'$tmp/g${g}_s$k.dat' using 1:2 with lines lc $g lw 1 dt 3 notitle")
  done
  paste -d' ' "$tmp"/g${g}_s*.dat | awk -v n="$k" 'NF == 2 * n { s = 0; for (i = 2; i <= NF; i += 2) s += $i; print $1, s / n }' \
    > "$tmp/g${g}_mean.dat"
  plots+=("'$tmp/g${g}_mean.dat' using 1:2 with lines lc $g lw 3 title '$label (mean of $k)'")
done
gnuplot <<GP
set terminal pngcairo size 900,560 font ",11" noenhanced
set output "$out"
set title "$title"
set xlabel "env steps"
set ylabel "test success rate"
set yrange [0:1.02]
set key bottom right
set grid
plot $(IFS=,; echo "${plots[*]}")
GP
echo "wrote $out"
