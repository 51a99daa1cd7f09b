#!/usr/bin/env bash
# Learning figures of runs, from their progress.csv, in env steps:
#   bench/summarize.sh RUN_DIR...
# per run: env steps when test success first reached 0.5 / 0.8 / 0.9 ("-" if never), mean test
# success over all epochs, best test success, final env steps; then the mean over the runs given.
set -euo pipefail
printf "%-44s %9s %9s %9s %9s %6s %10s\n" run to_0.5 to_0.8 to_0.9 mean_succ best env_steps
for d in "$@"; do
  d=${d%/}
  awk -F, -v name="$d" '
    NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
    {
      s = $col["test_success_rate"]; e = $col["env_steps"]
      n++; sum += s; if (s > best) best = s; last = e
      if (s >= 0.5 && !t5) t5 = e; if (s >= 0.8 && !t8) t8 = e; if (s >= 0.9 && !t9) t9 = e
    }
    END {
      printf "%-44s %9s %9s %9s %9.3f %6.3f %10d\n", name, t5 ? t5 : "-", t8 ? t8 : "-", t9 ? t9 : "-", sum / n, best, last
    }' "$d/progress.csv"
done | tee /tmp/tdaher_summary.$$
awk '{ for (i = 2; i <= 4; i++) if ($i != "-") { s[i] += $i; c[i]++ } else miss[i]++; m += $5; b += $6; n++ }
     END { printf "%-44s", "mean over " n " runs (runs that reached it)";
           for (i = 2; i <= 4; i++) printf " %9s", c[i] ? sprintf("%d", s[i] / c[i]) (miss[i] ? "*" : "") : "-";
           printf " %9.3f %6.3f\n", m / n, b / n }' /tmp/tdaher_summary.$$
rm -f /tmp/tdaher_summary.$$
