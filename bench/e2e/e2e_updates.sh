#!/usr/bin/env bash
# End-to-end TD3 gradient updates per second through the real host, one
# actor sampler at a time, with the replay holding N transitions.
#
#   bench/e2e/e2e_updates.sh [BUILD_DIR] [N] [UPDATE_STEPS] [ROUNDS] [ALG]
#
# ALG (default td3) is the algorithm plugin; with redq every step is its G =
# 20 critic updates, so the rates are environment steps per second.
# VMFER_E2E_SAMPLERS="same vmf-uncertainty" times only those actor samplers;
# an entry PLUGIN+KEY=VALUE (vmf-rank+alpha=0) also sets actor_sampler.KEY.
# bench-gradients (bench/e2e) draws as uniform does but asks for the vMF
# samplers' gradient feedback: its ratio is the ceiling of such a sampler.
#
# The replay is filled with N random warm-up steps on bench-env (obs 11,
# action 3: Hopper's sizes), then UPDATE_STEPS steps run with one critic
# update each (TD3: one actor update every second step). A run's rate is
# steps per second of process CPU time (train.csv's cpu_time_s) after
# warm-up, which other jobs on a shared machine disturb less than wall time
# (run.threads = 1: the learner uses one thread). The samplers take
# turns for ROUNDS rounds, each round starting one sampler further on; each
# run is compared with the "same" run of its round (the TD3 baseline: the
# actor reuses the uniform critic batch) and the median of those ratios is
# printed, with each sampler's median rate, and the machine's GEMM rate
# before and after the rounds (bench/learner/learner_bench --gemm-only,
# when it is built).
set -euo pipefail
build="${1:-build}"
n="${2:-1000000}"
updates="${3:-2000}"
rounds="${4:-3}"
alg="${5:-td3}"
exe="$build/bin/vmfer"
export VMFER_PLUGIN_PATH="$build/bench/plugins"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

rate() {  # steps per CPU-second over the train.csv rows after warm-up
  awk -F, -v w="$n" 'NR == 1 { for (i = 1; i <= NF; i++) { if ($i == "cpu_time_s") c = i; if ($i == "step") s = i }; next }
                     $s <= w + 200 { s0 = $s; c0 = $c; next }
                     { s1 = $s; c1 = $c } END { printf "%.1f", (s1 - s0) / (c1 - c0) }' "$1"
}

# VMFER_E2E_SAMPLERS (space-separated, "same" first) narrows the list.
read -r -a samplers <<<"${VMFER_E2E_SAMPLERS:-same uniform bench-gradients vmf-uncertainty vmf-rank}"
# The machine's GEMM rate before and after the rounds (bench/learner).
gemm() {
  if [ -x "$build/bin/learner_bench" ]; then
    "$build/bin/learner_bench" --gemm-only --repeat 3 --seconds 1
  else
    echo "sgemm: not measured ($build/bin/learner_bench is not built)"
  fi
}
gemm_before="$(gemm)"
declare -A rates
count=${#samplers[@]}
for ((round = 1; round <= rounds; round++)); do
  # Round r starts at the r-th sampler, so that over the rounds every
  # sampler runs in every position of a round (a run's place in its round
  # would otherwise bias its ratio).
  for ((i = 0; i < count; i++)); do
    sampler="${samplers[$(((round - 1 + i) % count))]}"
    out="$tmp/$sampler-$round"
    plugin="${sampler%%+*}"
    extra=()
    [ "$plugin" != "$sampler" ] && extra=(--set "actor_sampler.${sampler#*+}")
    "$exe" train --set env.plugin=bench-env --set algorithm.plugin="$alg" \
      --set actor_sampler.plugin="$plugin" "${extra[@]}" \
      --set run.steps=$((n + updates)) --set run.warmup_steps="$n" \
      --set run.log_every=200 --set run.eval_episodes=0 --set run.progress=off \
      --set replay.capacity="$n" --out "$out" 2>/dev/null
    rates[$sampler]+="$(rate "$out/train.csv") "
  done
done

median() { tr ' ' '\n' <<<"$1" | grep . | sort -g | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }
# Ratios are taken within each round (runs adjacent in time), then the median
# over rounds: a slow spell of the machine then moves both sides of a ratio.
paired() {
  awk -v a="$1" -v b="$2" 'BEGIN { n = split(a, x, " "); split(b, y, " ");
                                   for (i = 1; i <= n; i++) printf "%.3f ", x[i] / y[i] }'
}
gemm_after="$(gemm)"
printf "%s, N = %s, %s update steps, %s rounds\n" "$alg" "$n" "$updates" "$rounds"
printf "before the rounds: %s\nafter the rounds:  %s\n" "$gemm_before" "$gemm_after"
printf "%-18s %10s %14s   %s\n" "actor_sampler" "steps/s" "ratio to same" "(per round)"
for sampler in "${samplers[@]}"; do
  ratios="$(paired "${rates[$sampler]}" "${rates[same]}")"
  printf "%-18s %10s %14s   (%s)\n" "$sampler" "$(median "${rates[$sampler]}")" \
    "$(median "$ratios")" "${ratios% }"
done
