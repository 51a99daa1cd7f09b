#!/usr/bin/env bash
# Async throughput of the distributed `tdaher train` (replay + learner + N actor processes) beside
# its two limits, all measured in one run of this script on the same machine state:
#   1. limits: envs_bench BM_EnvStep (raw env steps/s of one core, per task), learner_bench
#      BM_DdpgUpdate/256 and /2048 (DDPG updates/s), replay_bench BM_HerSample (HER-sampled
#      transitions/s). Google Benchmark's rates are per CPU-second, i.e. what one core does.
#   2. `tdaher train` on FetchReach and FetchPush with a bounded budget (train.max_env_steps);
#      rates from progress.csv (env_steps, updates, wall_s) and from the nodes' logs
#      (RUN_DIR/logs/*.log, the learner's lines in RUN_DIR.out); each process's CPU seconds
#      from /proc while the run goes (sampled every second) and the machine's from /proc/stat.
#   3. a table: measured vs limits, the ratios, and where the CPU time goes.
#
#   bench/distributed_throughput.sh --domain N [--build DIR] [--out DIR] [--vendor fastdds|cyclonedds]
#                                   [--actors N] [--reach-steps N] [--push-steps N] [--tasks "reach push"]
#                                   [--set KEY=VALUE]... (more config overrides for both runs)
#                                   [--report-only]   (only the table, from an earlier run's OUT)
# e.g. bench/distributed_throughput.sh --domain 133 --build build-ddsbench
# Output: OUT/{reach,push}/ (the runs), OUT/*.json (benchmarks), OUT/summary.txt (the table).
#
# The replay's rate limiter holds updates per env step at batches_per_cycle / cycle env steps
# (docs/distributed.md), so the run goes at the pace of whichever side is slower per env step:
# actors (env step + policy + DDS) or learner (updates) + replay (HER sampling), on shared cores.
set -euo pipefail

die() { echo "distributed_throughput.sh: $*" >&2; exit 2; }
is_uint() { [[ $1 =~ ^[0-9]+$ ]]; }

root=$(cd "$(dirname "$0")/.." && pwd)
build=$root/build out=/tmp/tdaher_throughput domain="" vendor=fastdds actors=8
reach_steps=60000 push_steps=100000 tasks="reach push" report_only=0 sets=()
while (($#)); do
  case $1 in
    --report-only) report_only=1; shift ;;
    --set) (($# >= 2)) && [[ $2 == *=* ]] || die "--set needs KEY=VALUE"; sets+=(--set "$2"); shift 2 ;;
    --build|--out|--domain|--vendor|--actors|--reach-steps|--push-steps|--tasks)
      (($# >= 2)) || die "$1 needs a value"
      case $1 in
        --build) build=$2 ;; --out) out=$2 ;; --domain) domain=$2 ;; --vendor) vendor=$2 ;;
        --actors) actors=$2 ;; --reach-steps) reach_steps=$2 ;; --push-steps) push_steps=$2 ;; --tasks) tasks=$2 ;;
      esac
      shift 2 ;;
    -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
    *) die "unknown argument '$1' (see --help)" ;;
  esac
done
[[ -n $domain ]] || die "--domain is required (a DDS domain id 0..230 that no other run uses)"
is_uint "$domain" && ((domain <= 230)) || die "--domain '$domain' is not a domain id 0..230"
[[ $vendor == fastdds || $vendor == cyclonedds ]] || die "--vendor '$vendor' is not fastdds | cyclonedds"
is_uint "$actors" && ((actors >= 1)) || die "--actors '$actors' is not a positive whole number"
is_uint "$reach_steps" && ((reach_steps > 0)) || die "--reach-steps '$reach_steps' is not a positive whole number"
is_uint "$push_steps" && ((push_steps > 0)) || die "--push-steps '$push_steps' is not a positive whole number"
for t in $tasks; do [[ $t == reach || $t == push ]] || die "--tasks: '$t' is not reach | push"; done
[[ $build = /* ]] || build=$PWD/$build
bin=$build/bin
for b in tdaher envs_bench learner_bench replay_bench; do
  [[ -x $bin/$b ]] || die "$bin/$b not found: build it (cmake --build $build --target $b)"
done
mkdir -p "$out"
out=$(cd "$out" && pwd)
cores=$(nproc)
cd "$root"

log() { echo "[$(date +%T)] $*" >&2; }

# ---- 1. Limits

# Google Benchmark JSON -> "run_name value" lines for `field`, median aggregates only.
bench_medians() {  # file field
  awk -v field="\"$2\":" '
    $1 == "\"run_name\":" { gsub(/[",]/, "", $2); run = $2 }
    $1 == "\"aggregate_name\":" { gsub(/[",]/, "", $2); agg = $2 }
    $1 == field { v = $2; gsub(/,/, "", v); val = v }
    /^    }/ { if (agg == "median" && val != "") print run, val; run = agg = val = "" }' "$1"
}
gbench() {  # binary filter json
  "$bin/$1" --benchmark_filter="$2" --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
    --benchmark_out="$3" --benchmark_out_format=json > "${3%.json}.txt" 2>&1 || die "$1 failed, see ${3%.json}.txt"
}
if ((!report_only)); then
  log "limits: envs_bench (BM_EnvStep, FetchReach = /0, FetchPush = /1)"
  gbench envs_bench '^BM_EnvStep/[01]$' "$out/envs_bench.json"
  log "limits: learner_bench (BM_DdpgUpdate/256, /2048)"
  gbench learner_bench '^BM_DdpgUpdate/' "$out/learner_bench.json"
  log "limits: replay_bench (BM_HerSample/256, /2048; fills a 1M-transition store first)"
  gbench replay_bench '^BM_HerSample/' "$out/replay_bench.json"
fi
env_rate() { bench_medians "$out/envs_bench.json" items_per_second | awk -v r="BM_EnvStep/$1" '$1 == r { print $2 }'; }
# upd_rate BATCH [THREADS]: updates per second of the learner on THREADS threads (default 1: what
# one core does; the node's ddpg.threads may use more, on cores the actors share). Empty when the
# bench has no such count (it runs 1 and 2).
upd_rate() { bench_medians "$out/learner_bench.json" updates |
  awk -v r="BM_DdpgUpdate/batch:$1/hidden:256/layer_norm:0/threads:${2:-1}/real_time" '$1 == r { print $2 }'; }
her_rate() { bench_medians "$out/replay_bench.json" transitions/s | awk -v r="BM_HerSample/$1" '$1 == r { print $2 }'; }
# the task index of BM_EnvStep/<i> must be the one assumed above
grep -q '"label": "FetchReach' "$out/envs_bench.json" && grep -q '"label": "FetchPush' "$out/envs_bench.json" ||
  die "envs_bench's BM_EnvStep/0 and /1 are no longer FetchReach and FetchPush: fix the filter"

# ---- 2. Training runs

cpu_line() { awk '$1 == "cpu" { print $2, $3, $4, $5, $6, $7, $8, $9 }' /proc/stat; }

# Every second, for each child of $1 (replay, learner, actor) and $1 itself: its CPU ticks (all
# threads, /proc/PID/stat), its main thread's CPU and run-queue wait in ns (/proc/PID/schedstat:
# time it was runnable but another process had the core), the same summed over its threads, and
# when it was first and last seen (the thread sums: the largest seen). At the end one line per
# process into $2:
#   role ticks main_cpu_ns main_wait_ns threads_cpu_ns threads_wait_ns first_s last_s
# A process's last second before it exits is not seen.
sample_cpu() {
  declare -A line role first tcs tws
  local c f f2 m t tc tw now
  while kill -0 "$1" 2>/dev/null; do
    now=$EPOCHREALTIME
    for c in $(ps -o pid= --ppid "$1" 2>/dev/null) "$1"; do
      read -r -a f < "/proc/$c/stat" 2>/dev/null || continue
      read -r -a m < "/proc/$c/schedstat" 2>/dev/null || continue
      tc=0 tw=0
      for t in /proc/"$c"/task/*/schedstat; do
        read -r -a f2 < "$t" 2>/dev/null || continue
        tc=$((tc + f2[0])) tw=$((tw + f2[1]))
      done
      if [[ -z ${role[$c]:-} ]]; then
        if [[ $c == "$1" ]]; then role[$c]=supervisor
        else role[$c]=$(tr '\0' ' ' < "/proc/$c/cmdline" 2>/dev/null | awk '{ print $2 }'); fi
        first[$c]=$now
      fi
      # the thread sums drop when threads end (an actor's workers at its stop): keep the largest
      ((tc > ${tcs[$c]:-0})) && tcs[$c]=$tc && tws[$c]=$tw
      line[$c]="$((f[13] + f[14])) ${m[0]} ${m[1]} ${tcs[$c]} ${tws[$c]} ${first[$c]} $now"
    done
    sleep 1
  done
  for c in "${!line[@]}"; do echo "${role[$c]} ${line[$c]}"; done > "$2"
}

run_task() {  # name config steps
  local name=$1 config=$2 steps=$3 dir=$out/$1
  rm -rf "$dir" "$dir.out" "$dir.cpu" "$dir.stat"
  log "train $name: $config, $actors actors, $steps env steps, $vendor domain $domain -> $dir"
  local s0 s1 t0 t1 rc=0
  s0=$(cpu_line)
  t0=$(date +%s.%N)
  "$bin/tdaher" train --config "$config" --run-dir "$dir" --actors "$actors" --set dds.domain_id="$domain" \
    --set dds.vendor="$vendor" --set train.max_env_steps="$steps" --set train.epochs=1000000 "${sets[@]}" > "$dir.out" 2>&1 &
  local tpid=$!
  sample_cpu "$tpid" "$dir.cpu" &
  local spid=$!
  wait "$tpid" || rc=$?
  wait "$spid" || true
  t1=$(date +%s.%N)
  s1=$(cpu_line)
  echo "$t0 $t1 $rc $s0 $s1" > "$dir.stat"
  ((rc == 0)) || log "train $name exited $rc (see $dir.out)"
}

for t in $tasks; do
  ((!report_only)) || break
  case $t in
    reach) run_task reach config/fetch_reach.yaml "$reach_steps" ;;
    push) run_task push config/fetch_push.yaml "$push_steps" ;;
  esac
done

# ---- 3. The table

cfg() { awk -v k="$2:" '$1 == k { print $2; exit }' "$1/config.yaml"; }
summary() {  # name env_bench_index
  local name=$1 dir=$out/$1 batch spi nt lthreads
  [[ -f $dir/progress.csv ]] || { echo "$name: no progress.csv (run failed?)"; return; }
  batch=$(cfg "$dir" batch_size)
  nt=$(cfg "$dir" n_test_rollouts)
  # the learner's threads (ddpg.threads, the first `threads:` key; 0: one per core), at most the cores
  lthreads=$(cfg "$dir" threads)
  [[ -z $lthreads || $lthreads == 0 || $lthreads -gt $cores ]] && lthreads=$cores
  spi=$(sed -n 's/.* \([0-9.e+]*\) samples per inserted transition.*/\1/p' "$dir.out" | head -1)
  local E L LT S
  E=$(env_rate "$2") L=$(upd_rate "$batch") LT=$(upd_rate "$batch" "$lthreads") S=$(her_rate "$batch")
  # the nodes' own counts: learner (train's stdout), actors and replay (logs)
  local learner_line actor_sum replay_line
  learner_line=$(sed -n 's/.*learner: done; \([0-9]*\) env steps, \([0-9]*\) updates.*/\1 \2/p' "$dir.out" | tail -1)
  actor_sum=$(cat "$dir"/logs/actor-*.log 2>/dev/null |
    sed -n 's/.*actor: stopping; \([0-9]*\) episodes, \([0-9]*\) evals.*/\1 \2/p' | awk '{ e += $1; v += $2 } END { print e + 0, v + 0 }')
  replay_line=$(sed -n 's/.*replay: stopping; \([0-9]*\) episodes inserted.* \([0-9]*\) batches served.*/\1 \2/p' \
    "$dir/logs/replay.log" 2>/dev/null | tail -1)
  awk -F, -v name="$name" -v batch="$batch" -v spi="$spi" -v nt="$nt" -v E="$E" -v L="$L" -v LT="$LT" -v S="$S" \
      -v cores="$cores" -v lthreads="$lthreads" -v actors="$actors" -v stat="$(cat "$dir.stat")" -v learner="${learner_line:-0 0}" \
      -v actor_sum="$actor_sum" -v replay="${replay_line:-0 0}" -v cpu="$(cat "$dir.cpu" 2>/dev/null)" -v hz="$(getconf CLK_TCK)" '
    NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
    { n++; es[n] = $col["env_steps"]; up[n] = $col["updates"]; w[n] = $col["wall_s"]; ts[n] = $col["test_success_rate"] }
    END {
      split(stat, st, " ")  # t0 t1 rc, then /proc/stat cpu fields before (8) and after (8)
      wall = st[2] - st[1]
      busy0 = st[4] + st[5] + st[6] + st[9] + st[10] + st[11]; all0 = busy0 + st[7] + st[8]
      busy1 = st[12] + st[13] + st[14] + st[17] + st[18] + st[19]; all1 = busy1 + st[15] + st[16]
      machine_busy = (busy1 - busy0) / (all1 - all0); nice_share = (st[13] - st[5]) / (all1 - all0)
      ncpu = split(cpu, c, "\n")
      for (i = 1; i <= ncpu; i++) {
        split(c[i], f, " "); ro = f[1]; sec[ro] += f[2] / hz; procs[ro]++
        life[ro] += f[8] - f[7] + 1  # seconds seen (+1: the unseen last second)
        mcpu[ro] += f[3] / 1e9; mwait[ro] += f[4] / 1e9; tcpu[ro] += f[5] / 1e9; twait[ro] += f[6] / 1e9
      }
      run_cpu = sec["learner"] + sec["replay"] + sec["actor"] + sec["supervisor"]
      split(learner, lr, " "); split(actor_sum, as, " "); split(replay, rp, " ")
      r = spi / batch  # updates per env step the rate limiter holds
      # steady state: first row to the one before the final-eval row (all rows if fewer than 3)
      a = 1; b = n >= 3 ? n - 1 : n
      env_s = b > a ? (es[b] - es[a]) / (w[b] - w[a]) : es[n] / w[n]
      upd_s = b > a ? (up[b] - up[a]) / (w[b] - w[a]) : up[n] / w[n]
      env_all = es[n] / w[n]; upd_all = up[n] / w[n]
      actor_steps = (as[1] + as[2] * nt) * 50  # exploring + test episodes the actors ran
      got = run_cpu / wall  # cores the run actually had
      env_lim = E * cores; learner_env = L / r
      k = actor_steps / lr[1]  # actor env steps (explore + test) per stored env step
      per_step = k / E + r / L + r * batch / S  # CPU-seconds per stored env step: env, update, HER sample
      # the learner cannot use more cores than its threads: on them it would allow learner_env each
      learner_cap = learner_env * lthreads
      joint = cores / per_step; if (joint > learner_cap) joint = learner_cap
      joint_got = got / per_step; if (joint_got > learner_cap) joint_got = learner_cap
      # The same with the learner at the CPU cost its bench measures on the run thread count
      # (lthreads x its time per update: a 2-thread update costs more CPU than a 1-thread one),
      # capped at that bench rate: the components as they are configured, not ideally scaled.
      if (LT != "" && lthreads > 1) {
        per_step_t = k / E + r * lthreads / LT + r * batch / S
        joint_t = cores / per_step_t; if (joint_t > LT / r) joint_t = LT / r
      }
      printf "\n== %s: batch %d, %.4g samples per inserted transition = %.4g updates per env step\n", name, batch, spi, r
      printf "run: %d rows, final test success %.3f, %d env steps, %d updates in %.1f s of learner wall (train wall %.1f s, exit %d)\n",
             n, ts[n], es[n], up[n], w[n], wall, st[3]
      printf "nodes: learner %d env steps, %d updates; actors %d explore + %d test episodes (%d env steps); replay %d episodes, %d batches\n",
             lr[1], lr[2], as[1], as[2] * nt, actor_steps, rp[1], rp[2]
      printf "machine: %.0f%% busy during the run (%.0f%% niced: other trainings, builds); this run used %.2f of %d cores\n",
             100 * machine_busy, 100 * nice_share, got, cores
      printf "%-34s %12s %12s\n", "", "env steps/s", "updates/s"
      if (b > a) printf "%-34s %12.0f %12.1f\n", "measured, rows 0.." b - 1 " of progress", env_s, upd_s
      printf "%-34s %12.0f %12.1f\n", "measured, whole run (last row)", env_all, upd_all
      printf "%-34s %12.0f %12s   ratio %.3f\n", "env limit: 1 core x " cores " cores", env_lim, "", env_s / env_lim
      printf "%-34s %12.0f %12s   ratio %.3f\n", "  less the test episodes", env_lim / k, "", env_s / (env_lim / k)
      printf "%-34s %12.0f %12s   (reference)\n", "  1 core x " actors " actors", E * actors, ""
      printf "%-34s %12.0f %12.1f   ratio %.3f\n", "learner limit (1 thread)", learner_env, L, upd_s / L
      if (lthreads > 1) printf "%-34s %12.0f %12.1f   ratio %.3f\n", "  on its " lthreads " threads, if they scaled", learner_cap, L * lthreads, upd_s / (L * lthreads)
      if (joint_t) printf "%-34s %12.0f %12.1f   ratio %.3f\n", "  on its " lthreads " threads, by its bench", LT / r, LT, upd_s / LT
      printf "%-34s %12.0f %12.1f   ratio %.3f\n", "both on " cores " cores (env+test+upd+HER)", joint, joint * r, env_s / joint
      printf "%-34s %12.0f %12.1f   ratio %.3f\n", "  on the " sprintf("%.2f", got) " cores it got", joint_got, joint_got * r, env_s / joint_got
      if (joint_t) printf "%-34s %12.0f %12.1f   ratio %.3f\n", "  the learner at its " lthreads "-thread cost", joint_t, joint_t * r, env_s / joint_t
      printf "where the CPU went (s): learner %.1f (%.2f cores), replay %.1f (%.2f), actors %.1f (%.2f, %d processes), supervisor %.1f\n",
             sec["learner"], sec["learner"] / wall, sec["replay"], sec["replay"] / wall, sec["actor"], sec["actor"] / wall,
             procs["actor"], sec["supervisor"]
      printf "  per update: learner %.2f ms (bench %.2f ms), replay %.2f ms (of which HER sampling, bench: %.2f ms)\n",
             1e3 * sec["learner"] / lr[2], 1e3 / L, 1e3 * sec["replay"] / lr[2], 1e3 * batch / S
      printf "  per actor env step: %.1f us (raw env step %.1f us; the rest: policy, exploration, DDS, polling)\n",
             1e6 * sec["actor"] / actor_steps, 1e6 / E
      printf "  per stored env step: learner %.0f us, replay %.0f us, actors %.0f us (%.2f actor steps each: test episodes), all %.0f us\n",
             1e6 * sec["learner"] / lr[1], 1e6 * sec["replay"] / lr[1], 1e6 * sec["actor"] / lr[1], k, 1e6 * run_cpu / lr[1]
      # A main thread is computing, runnable but waiting for a core (other processes had it), or
      # asleep: waiting for work (learner: batches, i.e. the rate limiter; replay: episodes, credits).
      for (ro in life) if (ro == "learner" || ro == "replay") {
        printf "  %s main thread: computing %.0f%%, waiting for a core %.0f%%, waiting for work %.0f%% of its %.0f s\n", ro,
               100 * mcpu[ro] / life[ro], 100 * mwait[ro] / life[ro], 100 * (1 - (mcpu[ro] + mwait[ro]) / life[ro]), life[ro]
      }
      printf "  actors, all threads: %.1f s computing, %.1f s waiting for a core (%d processes over %.0f s each)\n",
             tcpu["actor"], twait["actor"], procs["actor"], life["actor"] / procs["actor"]
      learn_us = 1e6 * (r / L + r * batch / S); act_us = 1e6 * k / E
      printf "  from the benches: learner + replay %.0f us per env step on one thread (limit %.0f env steps/s; on %d threads %.0f),\n",
             learn_us, 1e6 / learn_us, lthreads, lthreads * 1e6 / learn_us
      printf "    actors %.0f us (raw env x %.2f) spread over the cores: %s bound\n", act_us, k,
             (learn_us > act_us ? "learner" : "actor")
    }' "$dir/progress.csv"
}
{
  echo "distributed_throughput.sh: $vendor, $actors actor processes, $cores cores, $(date -u +%FT%TZ), $(git rev-parse --short HEAD)$(git diff --quiet || echo ' (with uncommitted changes)')${sets[*]:+, ${sets[*]}}"
  printf "limits (median of 3 repetitions; rates per CPU-second, i.e. one core):\n"
  printf "  raw env steps/s: FetchReach %.0f, FetchPush %.0f\n" "$(env_rate 0)" "$(env_rate 1)"
  printf "  DDPG updates/s (FetchPush sizes): batch 256 %.1f, batch 2048 %.2f; on 2 threads %.1f, %.2f\n" \
    "$(upd_rate 256)" "$(upd_rate 2048)" "$(upd_rate 256 2)" "$(upd_rate 2048 2)"
  printf "  HER-sampled transitions/s: batch 256 %.3g, batch 2048 %.3g\n" "$(her_rate 256)" "$(her_rate 2048)"
  for t in $tasks; do
    case $t in reach) summary reach 0 ;; push) summary push 1 ;; esac
  done
} | tee "$out/summary.txt"
