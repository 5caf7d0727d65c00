#!/usr/bin/env bash
# Soak run: many power cycles in lockstep with turbulence through the node graph, sampling the
# memory (RSS) of every node process, then checking that the bag is complete.
#
#   scripts/soak.sh [--cycles N] [--turbulence I] [--seed S] [--out DIR] [-- FULL_CYCLE_OPTIONS...]
#
# Defaults: 20 cycles of the paper's scenario, turbulence 0.1. Leaves DIR/ as full_cycle.sh
# does plus DIR/memory.csv (wall time [s], node, RSS [kB]) and DIR/soak.json (memory growth per
# node, missed deadlines, bag completeness), and prints the summary. Exit 0 when every cycle
# completed, no deadline was missed, the bag holds every message the nodes say they sent and
# no node's memory grew by more than 10 % between the first and the last quarter of the run.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
die() { echo "soak: error: $*" >&2; exit 2; }
cycles=20 turbulence=0.1 seed=1 out="$REPO/out/soak"
extra=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --cycles) cycles=${2:?}; shift 2 ;;
    --turbulence) turbulence=${2:?}; shift 2 ;;
    --seed) seed=${2:?}; shift 2 ;;
    --out) out=${2:?}; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    -h|--help) sed -n '2,12p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown option '$1'" ;;
  esac
done
[[ -e "$out/bag" ]] && die "$out/bag exists; choose another --out"
mkdir -p "$out"
out="$(cd "$out" && pwd)"

bash "$REPO/scripts/full_cycle.sh" --cycles "$cycles" --turbulence "$turbulence" --seed "$seed" \
  --out "$out" "${extra[@]}" &
run=$!
echo "wall_s,node,rss_kb" >"$out/memory.csv"
t0=$(date +%s.%N)
while kill -0 "$run" 2>/dev/null; do
  for f in "$out"/nodes/*.pid; do
    [[ -f "$f" ]] || continue
    pid=$(<"$f")
    rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$pid/status" 2>/dev/null || true)
    [[ -n "$rss" ]] && echo "$(python3 -c "print(round($(date +%s.%N) - $t0, 1))"),$(basename "$f" .pid),$rss" >>"$out/memory.csv"
  done
  sleep 5
done
set +e
wait "$run"
rc=$?
set -e
# shellcheck disable=SC1091
source "$REPO/env.sh"
python -m kite_gu.apps.soak_report "$out" --cycles "$cycles" --full-cycle-exit "$rc"
