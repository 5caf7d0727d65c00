#!/usr/bin/env bash
# Replay regression: play the ground-unit sensor topics of a recorded run into a live
# estimator_node + controller_node (no simulator) and compare their outputs with the recorded
# ones, stamp by stamp.
#
#   scripts/replay.sh BAG [--params FILE] [--rate R] [--out DIR] [--tol T]
#
# BAG is a bag written by scripts/full_cycle.sh (its params.yaml beside it is used unless
# --params is given). Exit 0 when every recorded /gu/steering_cmd and /estimator/estimate is
# reproduced within T (default 1e-9); 1 when they differ; 2 on bad input.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
die() { echo "replay: error: $*" >&2; exit 2; }

[[ $# -ge 1 ]] || die "usage: scripts/replay.sh BAG [--params FILE] [--rate R] [--out DIR] [--tol T]"
case "$1" in -h|--help) sed -n '2,11p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;; esac
bag=$1; shift
[[ -d "$bag" || -f "$bag" ]] || die "no such bag '$bag'"
bag="$(cd "$(dirname "$bag")" && pwd)/$(basename "$bag")"
params="" rate=1.0 out="" tol=1e-9
while [[ $# -gt 0 ]]; do
  case "$1" in
    --params) params=${2:?--params needs a file}; shift 2 ;;
    --rate) rate=${2:?--rate needs a value}; shift 2 ;;
    --out) out=${2:?--out needs a directory}; shift 2 ;;
    --tol) tol=${2:?--tol needs a value}; shift 2 ;;
    *) die "unknown option '$1'" ;;
  esac
done
if [[ -z "$params" ]]; then
  params="$(dirname "$bag")/params.yaml"
  [[ -f "$params" ]] || die "no params.yaml beside the bag; pass --params"
fi
[[ -f "$params" ]] || die "--params: no such file '$params'"
[[ "$rate" =~ ^[0-9]+([.][0-9]+)?$ ]] || die "--rate: expected a number, got '$rate'"

bash "$REPO/scripts/setup.sh"
# shellcheck disable=SC1091
source "$REPO/env.sh"
out=${out:-"$REPO/out/replay"}
[[ -e "$out/replayed" ]] && die "$out/replayed exists; choose another --out"
mkdir -p "$out/logs"
params="$(cd "$(dirname "$params")" && pwd)/$(basename "$params")"

export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-$(( ($$ % 100) + 1 ))}
export PYTHONUNBUFFERED=1
prefix="$(python -c "from ament_index_python.packages import get_package_prefix as p; print(p('kite_gu'))")"
exe() { if command -v ros2 >/dev/null 2>&1; then exec ros2 run kite_gu "$@"; else local n=$1; shift; exec "$prefix/lib/kite_gu/$n" "$@"; fi; }

pids=() names=()
start() { local n=$1; shift; (exe "$n" --ros-args "$@") >"$out/logs/$n.log" 2>&1 & pids+=($!); names+=("$n"); }
stop() {  # pid name
  kill -TERM "$1" 2>/dev/null || true
  for _ in $(seq 1 100); do kill -0 "$1" 2>/dev/null || break; sleep 0.1; done
  kill -0 "$1" 2>/dev/null && { echo "replay: $2 did not stop; killing it" >&2; kill -KILL "$1"; }
  wait "$1" 2>/dev/null || true
}
cleanup() { local i; for (( i=${#pids[@]}-1; i>=0; i-- )); do stop "${pids[$i]}" "${names[$i]}"; done; pids=(); }
trap 'cleanup; exit 130' INT TERM

start recorder_node -p "output:=$out/replayed" \
  -p 'topics:=["/estimator/estimate", "/gu/steering_cmd", "/controller/state", "/controller/phase", "/clock"]'
start estimator_node -p "config:=$params" -p use_sim_time:=true
start controller_node -p "config:=$params" -p use_sim_time:=true
# the recorder must hear the outputs from the first one: wait for its subscriptions
python -m kite_gu.apps.wait_graph /estimator/estimate=2 /gu/steering_cmd=1 --timeout 30 \
  || { cleanup; die "the graph did not come up"; }
# the replay waits for a subscriber on each of its topics (the estimator) before it starts
set +e
# in lockstep with the controller's answers, as the simulator runs the recorded graph
(exe replay_node --ros-args -p "bag:=$bag" -p "rate:=$rate" -p wait_for_subscribers:=20.0 \
  -p lockstep:=/gu/steering_cmd \
  -p 'topics:=["/gu/line_angles", "/gu/drums", "/gu/wind"]') >"$out/logs/replay_node.log" 2>&1
rc=$?
set -e
cleanup
trap - INT TERM
[[ $rc -eq 0 ]] || { echo "replay: replay_node failed (exit $rc), see $out/logs/replay_node.log" >&2; exit 2; }
python -m kite_gu.apps.replay_check "$bag" "$out/replayed" --tol "$tol"
