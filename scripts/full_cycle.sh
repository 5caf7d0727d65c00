#!/usr/bin/env bash
# Fly full power cycles through the ROS 2 node graph, each node its own process, and record
# everything to a bag. No launch system: this script starts, watches and stops the processes.
#
#   scripts/full_cycle.sh [--retraction elevation|velocity-angle] [--cycles N] [--wind-speed V]
#       [--wind-direction RAD] [--reel-in-speed V] [--turbulence I] [--seed S]
#       [--side left|right] [--realtime] [--params FILE] [--out DIR] [--max-sim-time S]
#       [--compression none|zstd] [--fault SPEC ...] [--compose] [--set KEY=VALUE ...]
#
# --fault injects a fault (repeatable; syntax and designed reactions in docs/faults.md), e.g.
# dropout:line_angles@60+5, gust@60+5=0.5, stuck:steering@70+3, kill:controller_node@60.
# Leaves DIR/bag/ (rosbag2, MCAP), DIR/metrics.json, DIR/params.yaml, DIR/logs/*.log. Exit 0
# only if every cycle completed within the safety bounds. Discovery is restricted to localhost
# and a fresh ROS_DOMAIN_ID is used, so parallel runs never see each other.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

usage() { sed -n '2,18p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
die() { echo "full_cycle: error: $*" >&2; exit 2; }

retraction=elevation cycles=3 wind_speed="" wind_direction="" reel_in="" turbulence=""
seed="" side="" realtime=0 params="" out="" max_sim_time="" compression=none compose=0
sets=()
faults=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --retraction) [[ $# -ge 2 ]] || die "--retraction needs a value"
      case "$2" in elevation) retraction=elevation ;; velocity-angle|velocity_angle) retraction=velocity_angle ;;
        *) die "--retraction: expected elevation or velocity-angle, got '$2'" ;; esac; shift 2 ;;
    --cycles) [[ "${2:-}" =~ ^[1-9][0-9]*$ ]] || die "--cycles: expected a positive integer, got '${2:-}'"; cycles=$2; shift 2 ;;
    --wind-speed) wind_speed=${2:?--wind-speed needs a value}; shift 2 ;;
    --wind-direction) wind_direction=${2:?--wind-direction needs a value}; shift 2 ;;
    --reel-in-speed) reel_in=${2:?--reel-in-speed needs a value}; shift 2 ;;
    --turbulence) turbulence=${2:?--turbulence needs a value}; shift 2 ;;
    --seed) [[ "${2:-}" =~ ^[0-9]+$ ]] || die "--seed: expected a non-negative integer, got '${2:-}'"; seed=$2; shift 2 ;;
    --side) case "${2:-}" in left|right|nearest) side=$2 ;; *) die "--side: expected left or right, got '${2:-}'" ;; esac; shift 2 ;;
    --realtime) realtime=1; shift ;;
    --params) params=${2:?--params needs a file}; [[ -f "$params" ]] || die "--params: no such file '$params'"; shift 2 ;;
    --out) out=${2:?--out needs a directory}; shift 2 ;;
    --max-sim-time) max_sim_time=${2:?--max-sim-time needs seconds}; shift 2 ;;
    --compression) case "${2:-}" in none|zstd) compression=$2 ;; *) die "--compression: expected none or zstd, got '${2:-}'" ;; esac; shift 2 ;;
    --compose) compose=1; shift ;;
    --fault) faults+=("${2:?--fault needs a SPEC (docs/faults.md)}"); shift 2 ;;
    --set) sets+=("${2:?--set needs KEY=VALUE}"); shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done

bash "$REPO/scripts/setup.sh"
# shellcheck disable=SC1091
source "$REPO/env.sh"

out=${out:-"$REPO/out/full_cycle"}
if [[ -e "$out/bag" ]]; then
  die "$out/bag exists; choose another --out or remove it"
fi
mkdir -p "$out/logs"
out="$(cd "$out" && pwd)"

# --- the run's parameter file -------------------------------------------------------------
args=(--out "$out/params.yaml" --set "control.retraction.controller=$retraction"
      --set "control.supervisor.cycles=$cycles")
[[ -n "$params" ]] && args+=(--base "$params")
if [[ -n "$wind_speed" ]]; then
  args+=(--set "wind.speed=$wind_speed" --set "control.retraction.design_wind_speed=$wind_speed")
fi
[[ -n "$wind_direction" ]] && args+=(--set "wind.direction=$wind_direction")
if [[ -n "$reel_in" ]]; then
  args+=(--set "control.reeling.retraction_speed=-$reel_in" --set "control.retraction.design_reel_speed=-$reel_in")
fi
[[ -n "$turbulence" ]] && args+=(--set "wind.turbulence_intensity=$turbulence")
[[ -n "$seed" ]] && args+=(--set "sim.seed=$seed")
[[ -n "$side" ]] && args+=(--set "control.retraction.side=$side")
[[ $realtime -eq 1 ]] && args+=(--set "sim.mode=realtime")
for s in "${sets[@]}"; do args+=(--set "$s"); done
for f in "${faults[@]}"; do args+=(--fault "$f"); done
args+=(--process-faults "$out/process_faults.txt")
python -m kite_gu.apps.run_params "${args[@]}" || exit 2

# --- isolation ------------------------------------------------------------------------------
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
if [[ -z "${ROS_DOMAIN_ID:-}" ]]; then
  export ROS_DOMAIN_ID=$(( ($$ % 100) + 1 ))
fi
export PYTHONUNBUFFERED=1

# --- executables: ros2 run when there is a ros2 command, else the same file via the index ----
prefix="$(python -c "from ament_index_python.packages import get_package_prefix as p; print(p('kite_gu'))")"
run_exe() {  # name, args... (exec: the background job's PID is the node's own PID)
  local name=$1; shift
  if command -v ros2 >/dev/null 2>&1; then
    exec ros2 run kite_gu "$name" "$@"
  else
    exec "$prefix/lib/kite_gu/$name" "$@"
  fi
}

pids=()
names=()
mkdir -p "$out/nodes"
start() {  # name, ros args...
  local name=$1; shift
  (run_exe "$name" --ros-args -p "config:=$out/params.yaml" "$@") >"$out/logs/$name.log" 2>&1 &
  pids+=($!)
  names+=("$name")
  # for the monitor's process faults: the PID (rewritten on a restart) and the command line
  echo $! >"$out/nodes/$name.pid"
  if command -v ros2 >/dev/null 2>&1; then
    printf '%s\0' ros2 run kite_gu "$name" --ros-args -p "config:=$out/params.yaml" "$@" >"$out/nodes/$name.argv"
  else
    printf '%s\0' "$prefix/lib/kite_gu/$name" --ros-args -p "config:=$out/params.yaml" "$@" >"$out/nodes/$name.argv"
  fi
}
stop_restarted() {  # nodes the monitor restarted (not children of this shell)
  local f pid
  for f in "$out"/nodes/*.pid; do
    [[ -f "$f" ]] || continue
    pid=$(<"$f")
    local i known=0
    for i in "${pids[@]}"; do [[ "$i" == "$pid" ]] && known=1; done
    [[ $known -eq 1 ]] && continue
    if kill -0 "$pid" 2>/dev/null; then
      kill -CONT "$pid" 2>/dev/null || true
      kill -TERM "$pid" 2>/dev/null || true
      for _ in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -0 "$pid" 2>/dev/null && kill -KILL "$pid" 2>/dev/null
    fi
  done
}
stop_all() {
  stop_restarted
  local i
  # SIGTERM to every node but the recorder at once (one stopping alone would leave the others
  # without input long enough for their watchdogs to report it), then to the recorder, which
  # was started first and so hears everything; SIGKILL after 10 s. (Background jobs of a
  # non-interactive shell start with SIGINT ignored, so SIGINT would not reach them.)
  for (( i=${#pids[@]}-1; i>=1; i-- )); do
    kill -CONT "${pids[$i]}" 2>/dev/null || true  # a node a fault stopped must hear the TERM
    kill -TERM "${pids[$i]}" 2>/dev/null || true
  done
  for (( i=${#pids[@]}-1; i>=0; i-- )); do
    local pid=${pids[$i]}
    if [[ $i -eq 0 ]] && kill -0 "$pid" 2>/dev/null; then
      kill -CONT "$pid" 2>/dev/null || true
      kill -TERM "$pid" 2>/dev/null || true
    fi
    for _ in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    if kill -0 "$pid" 2>/dev/null; then
      echo "full_cycle: ${names[$i]} did not stop on SIGTERM; killing it" >&2
      kill -KILL "$pid" 2>/dev/null || true
    fi
    local rc=0
    wait "$pid" 2>/dev/null || rc=$?
    if [[ $rc -ne 0 ]]; then
      echo "full_cycle: ${names[$i]} exited with code $rc (log: $out/logs/${names[$i]}.log)" >&2
    fi
  done
  pids=()
}
trap 'stop_all; exit 130' INT TERM

start recorder_node -p "output:=$out/bag" -p "compression:=$compression"
if [[ $compose -eq 1 ]]; then
  [[ -s "$out/process_faults.txt" ]] && die "--compose: process faults need the nodes as separate processes"
  (exec python -m kite_gu.apps.container --nodes estimator_node,controller_node,reeling_node \
    --ros-args -p "config:=$out/params.yaml" -p use_sim_time:=true) >"$out/logs/container.log" 2>&1 &
  pids+=($!)
  names+=(container)
else
  start estimator_node -p use_sim_time:=true
  start controller_node -p use_sim_time:=true
  start reeling_node -p use_sim_time:=true
fi
# the recorder must hear every output from the first one: wait until it has subscribed to the
# topics of the nodes already up (the sim's own topics it finds as the sim starts)
python -m kite_gu.apps.wait_graph /gu/steering_cmd=1 /gu/main_drum_cmd=1 /estimator/estimate=1 \
  /estimator/wind=1 /controller/state=1 /reeling/state=1 /controller/phase=3 \
  /controller/reel_in_scale=2 --timeout 60 \
  || { stop_all; echo "full_cycle: the nodes did not come up; see $out/logs/" >&2; exit 1; }
# sim_node waits for the command publishers and for the subscribers of its streams
# (estimator, reeling, recorder) before the first step, so nothing is lost at the start.
start sim_node -p sim.startup_subscribers:=3

t0=$(date +%s.%N)
mon_args=(--cycles "$cycles" --process-faults "$out/process_faults.txt" --nodes-dir "$out/nodes"
          --logs-dir "$out/logs")
[[ -n "$max_sim_time" ]] && mon_args+=(--max-sim-time "$max_sim_time")
set +e
python -m kite_gu.apps.monitor "${mon_args[@]}"
mon=$?
set -e
t1=$(date +%s.%N)

# the nodes first, all at once, then the recorder (started first), which hears everything
stop_all
trap - INT TERM

wall=$(python -c "print(${t1} - ${t0})")
set +e
python -m kite_gu.apps.bag_metrics "$out/bag" --out "$out/metrics.json" --cycles "$cycles" \
  --wall-time "$wall"
metrics=$?
set -e
echo "full_cycle: bag $out/bag, metrics $out/metrics.json, logs $out/logs/"
if [[ $mon -ne 0 ]]; then
  echo "full_cycle: the run did not finish its cycles (monitor exit $mon); see $out/logs/" >&2
  exit 1
fi
exit $metrics
