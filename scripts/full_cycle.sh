#!/usr/bin/env bash
# Fly full power cycles through the ROS 2 node graph, each node its own process, and record
# everything to a bag. No launch system: this script starts, watches and stops the processes.
#
#   scripts/full_cycle.sh [--help] [SCENARIO OPTIONS] [--realtime] [--compression none|zstd]
#       [--compose] [--max-sim-time S]
#
# The options are parsed and validated in Python (kite_gu.apps.full_cycle_args, over the
# scenario options of kite_gu.scenario that scripts/run.sh takes too); `--help` lists them.
# It also makes DIR, refuses an existing DIR/bag, and writes DIR/params.yaml and
# DIR/process_faults.txt. Leaves DIR/bag/ (rosbag2, MCAP), DIR/metrics.json, DIR/params.yaml,
# DIR/logs/*.log. Exit 0 only if every cycle completed within the safety bounds, 2 on a bad
# option. Discovery is restricted to localhost and a fresh ROS_DOMAIN_ID is used, so parallel
# runs never see each other.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

bash "$REPO/scripts/setup.sh"
# shellcheck disable=SC1091
source "$REPO/env.sh"

# --- options, the run's directory and parameter file -----------------------------------------
# prints out=..., cycles=..., compression=..., compose=..., max_sim_time=... (shlex-quoted),
# or, for --help, a printf of the help and `exit 0`; exit 2 on a bad option
assignments="$(python -m kite_gu.apps.full_cycle_args --shell \
  --default-out "$REPO/out/full_cycle" "$@")" || exit $?
eval "$assignments"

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
  /controller/reel_in_scale=2 /controller/reel_in_speed=2 --timeout 60 \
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
