#!/usr/bin/env bash
# Regenerates the reports of the reproduction study (docs/results.md) from
# the committed result files under results/: one report per question, each
# in results/<block>/<report name>/.
#   scripts/study-report.sh [path/to/vmfer]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
vmfer="${1:-$root/build/bin/vmfer}"
cd "$root"
report() {  # report OUT [--last N] FOLDER...   (OUT under results/)
  local name="$1"; shift
  local last=5
  if [ "${1:-}" = "--last" ]; then last="$2"; shift 2; fi
  local have=()
  for d in "$@"; do [ -d "$d" ] && have+=("$d"); done
  [ ${#have[@]} -gt 0 ] || { echo "study-report: no results for $name" >&2; return 0; }
  "$vmfer" report "${have[@]}" --last "$last" --out "results/$name" >/dev/null
  echo "wrote results/$name/report.md"
}
# Table 1 at a reduced budget: TD3 and SAC, baseline against vMFER; the
# score of a run is the mean of its last 5 evaluations (80k-100k steps), and
# in the second report of all 20 (5k-100k: the area under the curve).
report study-td3/report results/study-td3 results/study-sac
report study-td3/report-curve --last 20 results/study-td3 results/study-sac
# SAC + PER: the critic batches from PER in both arms, the actor's from the
# same PER batch (baseline) or from vmf-uncertainty.
report study-sac-per/report results/study-sac-per
report study-sac-per/report-curve --last 20 results/study-sac-per
# The TD3 baseline with its paper's hyper-parameters (the baseline check).
report study-td3-fujimoto/report results/study-td3-fujimoto
# Figure 2: the shooting task; the score is the area under the learning
# curve, the mean of the 20 evaluations after warm-up.
report study-shooting/report --last 20 results/study-shooting
# Sparse rewards with HER: success rates, at the end (last 5 evaluations,
# 8k-10k steps) and over the whole curve (all 20: how fast).
report study-reach-her/report results/study-reach-her
report study-reach-her/report-curve --last 20 results/study-reach-her
# The authors' critic setting (the reference code's PER on the critic
# batches), against the uniform baseline of the same seed and budget.
report study-td3-per-reference/report results/study-td3-per-reference \
  results/study-td3/hopper_td3-uniform_s0
