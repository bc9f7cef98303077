#!/usr/bin/env bash
# Sweep step height and single-support time over the Talos listing-1 walk:
# plan every combination in parallel, replay each plan in pybullet, and
# collect one CSV row per plan (exit codes, simulation verdict).
#
#   examples/sweep.sh [OUTDIR] [HEIGHTS] [TIMES]
#   examples/sweep.sh sweep-out 0.03:0.09:0.02 0.7,0.78,0.9
#
# HEIGHTS and TIMES are --sweep value lists (start:stop:step or v1,v2,...).
# The same study in one command (both verdicts in one summary, docs/cli.md):
#   hwpg plan commands/talos-listing1.txt --sweep ... --simulate -o OUTDIR/ --summary OUTDIR/summary.csv
set -u
here="$(cd "$(dirname "$0")" && pwd)"
out="${1:-sweep-out}"
heights="${2:-0.03:0.09:0.02}"
times="${3:-0.7,0.78,0.9}"
script="$here/../commands/talos-listing1.txt"
mkdir -p "$out"

# 1. Plan every combination (exit code 0 only if all of them planned).
hwpg plan "$script" --sweep "stepheight=$heights" --sweep "singlesupporttime=$times" \
    -o "$out/" --summary "$out/plans.csv" -q
plan_status=$?
case $plan_status in
  0|3) ;;                       # 3: some plans were physically unacceptable: keep the others
  *) echo "sweep.sh: planning failed (exit $plan_status)" >&2; exit "$plan_status" ;;
esac

# 2. Replay each plan; exit code 3 means the robot fell.
echo "file,plan_exit,simulate_exit,verdict" > "$out/results.csv"
# columns: script,robot,output,label,exit_code,verdict,duration,samples,validation,simulation,worker,message
tail -n +2 "$out/plans.csv" | while IFS=, read -r script_path robot output label code verdict rest; do
  if [ "$code" != "0" ]; then
    echo "$(basename "$output"),$code,,not planned" >> "$out/results.csv"
    continue
  fi
  hwpg simulate "$output" -q
  sim=$?
  case $sim in
    0) v=stood ;;
    3) v=fell ;;
    *) v=error ;;
  esac
  echo "$(basename "$output"),$code,$sim,$v" >> "$out/results.csv"
done

column -s, -t < "$out/results.csv" 2>/dev/null || cat "$out/results.csv"
# The sweep succeeds if every plan that was made stood.
! grep -q ",fell$\|,error$" "$out/results.csv"
