#!/usr/bin/env bash
# CPU seconds per kite_gu process of one command (a benchmark aid: docs/benchmarks.md).
#   scripts/cpu_per_process.sh -- scripts/full_cycle.sh --cycles 1 --out /tmp/run
# Samples `ps -o times=` of every process whose command line names kite_gu every 0.5 s while
# the command runs and prints the last value of each, most first.
set -euo pipefail
[[ "${1:-}" == "--" ]] && shift
"$@" &
main=$!
declare -A cpu name
while kill -0 "$main" 2>/dev/null; do
  while read -r pid t args; do
    cpu[$pid]=$t
    name[$pid]="${args:0:100}"
  done < <(ps -eo pid=,times=,args= | grep -F kite_gu | grep -v -e grep -e cpu_per_process)
  sleep 0.5
done
wait "$main" || true
for p in "${!cpu[@]}"; do echo "${cpu[$p]} s  ${name[$p]}"; done | sort -rn
