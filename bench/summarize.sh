#!/usr/bin/env bash
# Learning figures of runs, from their progress.csv, in env steps:
#   bench/summarize.sh RUN_DIR...
# per run: env steps when test success first reached 0.5 / 0.8 / 0.9 ("-" if never), mean test
# success over all rows, best test success, final env steps; and the compute spent to 0.8 (or to
# the end when it was never reached): gradient updates, sampled transitions (updates x batch,
# the batch read from the run's config.yaml) and wall seconds. Then the mean over the runs given.
set -euo pipefail
printf "%-44s %9s %9s %9s %9s %6s %10s %9s %9s %8s\n" run to_0.5 to_0.8 to_0.9 mean_succ best env_steps \
  updates Msamples wall_s
for d in "$@"; do
  d=${d%/}
  batch=$(awk '$1 == "batch_size:" { print $2; exit }' "$d/config.yaml" 2>/dev/null || true)
  awk -F, -v name="$d" -v batch="${batch:-0}" '
    NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
    {
      s = $col["test_success_rate"]; e = $col["env_steps"]
      n++; sum += s; if (s > best) best = s; last = e
      if (s >= 0.5 && !t5) t5 = e; if (s >= 0.9 && !t9) t9 = e
      if (!t8) { u8 = $col["updates"]; w8 = $col["wall_s"] }
      if (s >= 0.8 && !t8) t8 = e
    }
    END {
      printf "%-44s %9s %9s %9s %9.3f %6.3f %10d %9d %9.1f %8.0f\n", name, t5 ? t5 : "-", t8 ? t8 : "-",
             t9 ? t9 : "-", sum / n, best, last, u8, u8 * batch / 1e6, w8
    }' "$d/progress.csv"
done | tee /tmp/tdaher_summary.$$
awk '{ for (i = 2; i <= 4; i++) if ($i != "-") { s[i] += $i; c[i]++ } else miss[i]++; m += $5; b += $6; n++ }
     END { printf "%-44s", "mean over " n " runs (runs that reached it)";
           for (i = 2; i <= 4; i++) printf " %9s", c[i] ? sprintf("%d", s[i] / c[i]) (miss[i] ? "*" : "") : "-";
           printf " %9.3f %6.3f\n", m / n, b / n }' /tmp/tdaher_summary.$$
rm -f /tmp/tdaher_summary.$$
