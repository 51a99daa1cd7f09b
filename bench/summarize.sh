#!/usr/bin/env bash
# Learning figures of runs, from their progress.csv, in env steps:
#   bench/summarize.sh RUN_DIR_OR_PROGRESS_CSV...
# per run: env steps when test success first reached 0.5 / 0.8 / 0.9 (first crossings, "-" if
# never); sust_0.8, the first row at which the mean of it and the two rows before it is >= 0.8 (a
# trailing mean of 3 rounds, decidable live: the "solved" that holds, issue 33); mean test success
# over all rows, best test success, final env steps; the compute spent to the first 0.8 (or to the
# end when it was never reached): gradient updates, sampled transitions (updates x batch, the batch
# read from the run's config.yaml, 0 without one) and wall seconds; and the last row's success with
# its 95 % Wilson interval over the round's test episodes (train.n_test_rollouts x train.n_actors
# from config.yaml: an in-process run's round; "?" without a config). Then the mean over the runs.
set -euo pipefail
printf "%-44s %8s %8s %9s %8s %9s %6s %10s %9s %9s %8s %s\n" run to_0.5 to_0.8 sust_0.8 to_0.9 mean_succ best \
  env_steps updates Msamples wall_s "last (95% Wilson, episodes)"
for d in "$@"; do
  d=${d%/}
  csv=$d
  [[ -d "$d" ]] && csv="$d/progress.csv"
  cfg="$(dirname "$csv")/config.yaml"
  value() { awk -v k="$1:" '$1 == k { print $2; exit }' "$cfg" 2>/dev/null || true; }
  batch=$(value batch_size) tests=$(value n_test_rollouts) workers=$(value n_actors)
  episodes=0
  [[ -n "$tests" && -n "$workers" ]] && episodes=$((tests * workers))
  awk -F, -v name="$d" -v batch="${batch:-0}" -v episodes="$episodes" '
    NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
    {
      s = $col["test_success_rate"]; e = $col["env_steps"]
      n++; sum += s; if (s > best) best = s; last = e; lasts = s
      prev2 = prev1; prev1 = cur; cur = s
      if (n >= 3 && (cur + prev1 + prev2) / 3 >= 0.8 - 1e-9 && !s8) s8 = e
      if (s >= 0.5 && !t5) t5 = e; if (s >= 0.9 && !t9) t9 = e
      if (!t8) { u8 = $col["updates"]; w8 = $col["wall_s"] }
      if (s >= 0.8 && !t8) t8 = e
    }
    END {
      if (episodes > 0) {  # Wilson score interval, z = 1.96
        z = 1.96; p = lasts; k = episodes; d = 1 + z * z / k
        c = (p + z * z / (2 * k)) / d; h = z * sqrt(p * (1 - p) / k + z * z / (4 * k * k)) / d
        wilson = sprintf("%.2f (%.2f-%.2f, %d)", p, c - h < 0 ? 0 : c - h, c + h > 1 ? 1 : c + h, k)
      } else wilson = sprintf("%.2f (?)", lasts)
      printf "%-44s %8s %8s %9s %8s %9.3f %6.3f %10d %9d %9.1f %8.0f %s\n", name, t5 ? t5 : "-", t8 ? t8 : "-",
             s8 ? s8 : "-", t9 ? t9 : "-", sum / n, best, last, u8, u8 * batch / 1e6, w8, wilson
    }' "$csv"
done | tee /tmp/tdaher_summary.$$
awk '{ for (i = 2; i <= 5; i++) if ($i != "-") { s[i] += $i; c[i]++ } else miss[i]++; m += $6; b += $7; n++ }
     END { printf "%-44s", "mean over " n " runs (runs that reached it)";
           for (i = 2; i <= 5; i++) printf " %8s", c[i] ? sprintf("%d", s[i] / c[i]) (miss[i] ? "*" : "") : "-";
           printf " %9.3f %6.3f\n", m / n, b / n }' /tmp/tdaher_summary.$$
rm -f /tmp/tdaher_summary.$$
