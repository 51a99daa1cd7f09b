#!/usr/bin/env bash
# One markdown row of the paper's Tables 2-4 for a group of runs (seeds of one arm):
#   bench/paper_table.sh LABEL [--epoch-steps N] PROGRESS_CSV_OR_RUN_DIR...
# columns: seeds | epochs to 0.8 test success (paper epochs of N env steps, default 40,000: 8
# workers x 2 episodes x 50 cycles x 50 steps), mean over the seeds that reached it, "n/N
# reached" | the same in env steps, first crossing / sustained (the first row whose mean with the
# two rows before it is >= 0.8; bench/summarize.sh's sust_0.8), each a mean over the seeds that
# reached it | average success rate (mean over each run's rows, then over
# seeds) | average highest success rate | env steps run (the shortest seed's).
set -euo pipefail
label=$1
shift
epoch=40000
if [[ "${1:-}" == "--epoch-steps" ]]; then epoch=$2; shift 2; fi
for f in "$@"; do
  [[ -d "$f" ]] && f="$f/progress.csv"
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
           { s = $col["test_success_rate"]; e = $col["env_steps"]; n++; sum += s; if (s > best) best = s; last = e
             if (s >= 0.8 && !t8) t8 = e
             p2 = p1; p1 = c; c = s; if (n >= 3 && (c + p1 + p2) / 3 >= 0.8 - 1e-9 && !s8) s8 = e }
           END { printf "%d %.6f %.6f %d %d\n", t8, sum / n, best, last, s8 }' "$f"
done | awk -v label="$label" -v epoch="$epoch" '
  { n++; if ($1 > 0) { t += $1; k++ } if ($5 > 0) { st += $5; sk++ } avg += $2; best += $3
    if (n == 1 || $4 < shortest) shortest = $4 }
  END {
    to_epochs = k ? sprintf("%.1f (%d/%d reached)", t / k / epoch, k, n) : sprintf("not reached (0/%d)", n)
    to_steps = (k ? sprintf("%.0fk", t / k / 1000) : "-") " / " (sk ? sprintf("%.0fk (%d/%d)", st / sk / 1000, sk, n) : "-")
    printf "| %s | %d | %s | %s | %.3f | %.3f | %.0fk |\n", label, n, to_epochs, to_steps, avg / n, best / n, shortest / 1000
  }'
