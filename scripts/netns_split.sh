#!/usr/bin/env bash
# The node graph split over two network namespaces ("hosts") joined by a veth pair, and the
# link between them cut for a while during the flight.
#
#   scripts/netns_split.sh [--out DIR] [--cycles N] [--cut-at SIM_S] [--cut-duration S]
#       [--cut-side gu|ctl] [--max-sim-time S] [--net A.B.C] [--fastdds-profile FILE]
#       [--capture] [--set KEY=VALUE ...]
#
# Namespace gu: sim_node, recorder_node, the monitor and a probe; namespace ctl:
# estimator_node, controller_node, reeling_node and a probe. Discovery:
# ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST plus ROS_STATIC_PEERS = the other namespace's
# address (no multicast), a fresh ROS_DOMAIN_ID. Flies in lockstep; when sim time reaches
# --cut-at (default 20 s) the veth is set down in namespace --cut-side (default ctl) for
# --cut-duration wall seconds (default 2), then up again. The run goes on until the monitor
# ends (--cycles done, or --max-sim-time). --fastdds-profile FILE is given to every process
# as FASTRTPS_DEFAULT_PROFILES_FILE (scripts/fastdds_cross_host.xml: writer heartbeat every
# 0.1 s instead of 3 s, so samples lost in the cut are repaired at once; docs/deployment.md).
# Leaves DIR/bag/, DIR/metrics.json, DIR/report.json (figures: discovery, missed deadlines,
# safe phase, recovery), DIR/params.yaml, DIR/logs/ (and DIR/logs/veth.pcap with --capture,
# which needs tcpdump).
# Needs root and `ip netns`. The namespaces and the veth pair are deleted on exit, whatever
# happens. Exit 0 when the run finished and commands and samples flowed again after the
# cut, 1 when not, 2 on bad options, 4 when network namespaces cannot be made here.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

usage() { sed -n '2,23p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
die() { echo "netns_split: error: $*" >&2; exit 2; }
say() { echo "[netns] $*" >&2; }

out="" cycles=1 cut_at=20 cut_duration=2 cut_side=ctl max_sim_time="" net=10.77.0 capture=0
profile=""
sets=()
num='^[0-9]+([.][0-9]+)?$'
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) out=${2:?--out needs a directory}; shift 2 ;;
    --cycles) [[ "${2:-}" =~ ^[1-9][0-9]*$ ]] || die "--cycles: expected a positive integer, got '${2:-}'"; cycles=$2; shift 2 ;;
    --cut-at) [[ "${2:-}" =~ $num ]] || die "--cut-at: expected seconds, got '${2:-}'"; cut_at=$2; shift 2 ;;
    --cut-duration) [[ "${2:-}" =~ $num ]] || die "--cut-duration: expected seconds, got '${2:-}'"; cut_duration=$2; shift 2 ;;
    --cut-side) case "${2:-}" in gu|ctl) cut_side=$2 ;; *) die "--cut-side: expected gu or ctl, got '${2:-}'" ;; esac; shift 2 ;;
    --max-sim-time) [[ "${2:-}" =~ $num ]] || die "--max-sim-time: expected seconds, got '${2:-}'"; max_sim_time=$2; shift 2 ;;
    --net) [[ "${2:-}" =~ ^[0-9]{1,3}\.[0-9]{1,3}\.[0-9]{1,3}$ ]] || die "--net: expected A.B.C, got '${2:-}'"; net=$2; shift 2 ;;
    --fastdds-profile) profile=${2:?--fastdds-profile needs a file}
      [[ -f "$profile" ]] || die "--fastdds-profile: no such file '$profile'"; shift 2 ;;
    --capture) capture=1; shift ;;
    --set) sets+=("${2:?--set needs KEY=VALUE}"); shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done

if [[ $(id -u) -ne 0 ]]; then
  echo "netns_split: network namespaces need root" >&2; exit 4
fi
if ! ip netns list >/dev/null 2>&1; then
  echo "netns_split: 'ip netns' is not available" >&2; exit 4
fi
if [[ $capture -eq 1 ]] && ! command -v tcpdump >/dev/null 2>&1; then
  die "--capture needs tcpdump"
fi

bash "$REPO/scripts/setup.sh"
# shellcheck disable=SC1091
source "$REPO/env.sh"

out=${out:-"$REPO/out/netns_split"}
if [[ -e "$out/bag" ]]; then
  die "$out/bag exists; choose another --out or remove it"
fi
mkdir -p "$out/logs"
out="$(cd "$out" && pwd)"
rm -f "$out"/logs/*.jsonl "$out/report.json" "$out/metrics.json"

# --- the run's parameter file ---------------------------------------------------------------
args=(--out "$out/params.yaml" --set "control.supervisor.cycles=$cycles")
for s in "${sets[@]}"; do args+=(--set "$s"); done
python -m kite_gu.apps.run_params "${args[@]}" || exit 2

# --- discovery: only the peer's address and localhost, a fresh domain -----------------------
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
unset ROS_LOCALHOST_ONLY
if [[ -z "${ROS_DOMAIN_ID:-}" ]]; then
  export ROS_DOMAIN_ID=$(( ($$ % 100) + 1 ))
fi
export PYTHONUNBUFFERED=1
if [[ -n "$profile" ]]; then
  FASTRTPS_DEFAULT_PROFILES_FILE="$(cd "$(dirname "$profile")" && pwd)/$(basename "$profile")"
  export FASTRTPS_DEFAULT_PROFILES_FILE
fi
ip_gu="$net.1" ip_ctl="$net.2"
ns_gu="kgu$$" ns_ctl="kctl$$" dev_gu="kvg$$" dev_ctl="kvc$$"

pids=()
names=()
declare -A started=()
cleaned=0
stop_all() {
  local i
  # reverse start order, SIGTERM then SIGKILL (background jobs of a non-interactive shell
  # start with SIGINT ignored)
  for (( i=${#pids[@]}-1; i>=0; i-- )); do
    local pid=${pids[$i]}
    if kill -0 "$pid" 2>/dev/null; then
      kill -TERM "$pid" 2>/dev/null || true
      for _ in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      if kill -0 "$pid" 2>/dev/null; then
        say "${names[$i]} did not stop on SIGTERM; killing it"
        kill -KILL "$pid" 2>/dev/null || true
      fi
    fi
    local rc=0
    wait "$pid" 2>/dev/null || rc=$?
    if [[ $rc -ne 0 && $rc -ne 143 ]]; then
      say "${names[$i]} exited with code $rc (log: $out/logs/${names[$i]}.log)"
    fi
  done
  pids=()
  names=()
}
# shellcheck disable=SC2317  # called by the EXIT trap
cleanup() {
  [[ $cleaned -eq 1 ]] && return
  cleaned=1
  stop_all
  local ns pid
  for ns in "$ns_gu" "$ns_ctl"; do
    if ip netns list 2>/dev/null | grep -qw "$ns"; then
      # only this run's processes can be in its namespaces; none should be left
      for pid in $(ip netns pids "$ns" 2>/dev/null); do
        say "process $pid still in $ns; killing it"
        kill -KILL "$pid" 2>/dev/null || true
      done
      ip netns delete "$ns" 2>/dev/null || say "could not delete namespace $ns"
    fi
  done
  # the veth pair goes with its namespaces; make sure no end was left in this namespace
  for dev in "$dev_gu" "$dev_ctl"; do
    if ip link show "$dev" >/dev/null 2>&1; then ip link delete "$dev" 2>/dev/null || true; fi
  done
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# --- the two "hosts" -------------------------------------------------------------------------
ip netns add "$ns_gu" || { echo "netns_split: cannot create a network namespace" >&2; exit 4; }
ip netns add "$ns_ctl" || { echo "netns_split: cannot create a network namespace" >&2; exit 4; }
ip link add "$dev_gu" netns "$ns_gu" type veth peer name "$dev_ctl" netns "$ns_ctl"
ip -n "$ns_gu" addr add "$ip_gu/24" dev "$dev_gu"
ip -n "$ns_ctl" addr add "$ip_ctl/24" dev "$dev_ctl"
for ns in "$ns_gu" "$ns_ctl"; do ip -n "$ns" link set lo up; done
ip -n "$ns_gu" link set "$dev_gu" up
ip -n "$ns_ctl" link set "$dev_ctl" up
# Fast DDS takes a participant's interfaces when it is created: one created while its link has
# no carrier yet never talks over that link (docs/deployment.md). The kernel reports the carrier
# (LOWER_UP) and the operational state (state UP) a moment after `link set up`: wait for both.
wait_link() {  # namespace, device
  local end=$(( SECONDS + 10 ))
  until ip -n "$1" -o link show "$2" | grep -q 'LOWER_UP.* state UP '; do
    (( SECONDS < end )) || { echo "netns_split: $2 in $1 did not come up" >&2; exit 4; }
    sleep 0.05
  done
}
wait_link "$ns_gu" "$dev_gu"
wait_link "$ns_ctl" "$dev_ctl"
say "namespaces $ns_gu ($ip_gu: sim, recorder) and $ns_ctl ($ip_ctl: estimator, controller," \
  "reeling), domain $ROS_DOMAIN_ID, discovery LOCALHOST + static peer"

prefix="$(python -c "from ament_index_python.packages import get_package_prefix as p; print(p('kite_gu'))")"
start() {  # namespace, log name, command... (exec: the job's PID is the program's own)
  local ns=$1 name=$2; shift 2
  local peer=$ip_ctl
  [[ $ns == "$ns_ctl" ]] && peer=$ip_gu
  (exec ip netns exec "$ns" env ROS_STATIC_PEERS="$peer" "$@") >"$out/logs/$name.log" 2>&1 &
  pids+=($!)
  names+=("$name")
  started[$name]=$(date +%s.%N)
}
node() {  # namespace, node, ros args...
  local ns=$1 name=$2; shift 2
  start "$ns" "$name" "$prefix/lib/kite_gu/$name" --ros-args -p "config:=$out/params.yaml" "$@"
}
in_ns() {  # namespace, command... in the foreground, with the peer set like the nodes
  local ns=$1; shift
  local peer=$ip_ctl
  [[ $ns == "$ns_ctl" ]] && peer=$ip_gu
  ip netns exec "$ns" env ROS_STATIC_PEERS="$peer" "$@"
}
wait_event() {  # file, pattern, timeout [s]: wait until a probe has written the event
  local file=$1 pattern=$2 end=$(( SECONDS + $3 ))
  until grep -q "$pattern" "$file" 2>/dev/null; do
    (( SECONDS < end )) || return 1
    sleep 0.05
  done
}
fail() { say "$*; see $out/logs/"; exit 1; }

probe="$REPO/scripts/netns_probe.py"
bring_up() {  # seconds to wait: capture, gu probe, recorder, then a fresh participant in ctl
  if [[ $capture -eq 1 ]]; then
    start "$ns_gu" tcpdump tcpdump -i "$dev_gu" -n -s 128 -w "$out/logs/veth.pcap" udp
  fi
  start "$ns_gu" probe_gu python "$probe" probe --name probe_gu \
    --out "$out/logs/probe_gu.jsonl" --status "$out/logs/sim_time" --watch /gu/steering_cmd \
    --watch /gu/main_drum_cmd --watch /estimator/estimate --expect-node controller_node \
    --expect-node estimator_node --expect-node reeling_node
  node "$ns_gu" recorder_node -p "output:=$out/bag"
  wait_event "$out/logs/probe_gu.jsonl" '"created"' 30 || fail "the gu probe did not start"
  # discovery across the link: the ctl probe finds the recorder in gu
  start "$ns_ctl" probe_ctl python "$probe" probe --name probe_ctl \
    --out "$out/logs/probe_ctl.jsonl" --watch /clock --watch /gu/line_angles --watch /gu/drums \
    --expect-node recorder_node --expect-node sim_node
  wait_event "$out/logs/probe_ctl.jsonl" '"node": "recorder_node"' "$1"
}
if ! bring_up 30; then
  # Seen once in fifteen runs: no discovery across the link for a minute, cause unknown
  # (docs/deployment.md). Keep the evidence, then start these processes once more.
  { for ns in "$ns_gu" "$ns_ctl"; do
      echo "== $ns"; ip -n "$ns" -s link; ip -n "$ns" addr; ip netns exec "$ns" ss -uapn
    done; } >"$out/logs/discovery_failure.txt" 2>&1
  say "no discovery across the link in 30 s (logs/discovery_failure.txt); starting again"
  stop_all
  mkdir -p "$out/logs/first_attempt"
  mv "$out"/logs/*.jsonl "$out"/logs/*.log "$out/logs/first_attempt/" 2>/dev/null || true
  rm -rf "$out/bag" "$out/logs/veth.pcap"
  bring_up 60 || fail "the ctl namespace does not see the recorder across the link"
fi
node "$ns_ctl" estimator_node -p use_sim_time:=true
node "$ns_ctl" controller_node -p use_sim_time:=true
node "$ns_ctl" reeling_node -p use_sim_time:=true
# the recorder (gu) must have subscribed to every topic of the ctl nodes before the sim starts;
# the gu probe adds one subscriber to the commands and the estimate, each probe one to the phase
in_ns "$ns_gu" python -m kite_gu.apps.wait_graph /gu/steering_cmd=2 /gu/main_drum_cmd=2 \
  /estimator/estimate=2 /estimator/wind=1 /controller/state=1 /reeling/state=1 \
  /controller/phase=5 --timeout 90 >"$out/logs/wait_graph.log" 2>&1 \
  || fail "the nodes did not come up across the link"
node "$ns_gu" sim_node -p sim.startup_subscribers:=3

mon_args=(--cycles "$cycles" --startup-timeout 90)
[[ -n "$max_sim_time" ]] && mon_args+=(--max-sim-time "$max_sim_time")
start "$ns_gu" monitor python -m kite_gu.apps.monitor "${mon_args[@]}"
mon_pid=${pids[-1]}
t0=$(date +%s.%N)

# --- the cut -----------------------------------------------------------------------------------
say "flying; the link goes down in ${cut_side} at sim t = $cut_at s for $cut_duration s"
while :; do
  kill -0 "$mon_pid" 2>/dev/null || fail "the run ended before sim t = $cut_at s"
  t=$(cat "$out/logs/sim_time" 2>/dev/null || echo nan)
  if [[ $t != nan ]] && awk -v t="$t" -v c="$cut_at" 'BEGIN { exit !(t >= c) }'; then break; fi
  sleep 0.02
done
cut_ns=$ns_ctl cut_dev=$dev_ctl
[[ $cut_side == gu ]] && cut_ns=$ns_gu cut_dev=$dev_gu
t_down=$(date +%s.%N)
ip -n "$cut_ns" link set "$cut_dev" down
sleep "$cut_duration"
ip -n "$cut_ns" link set "$cut_dev" up
t_up=$(date +%s.%N)
cat >"$out/logs/cut.json" <<EOF
{"down": $t_down, "up": $t_up, "sim": $t, "side": "$cut_side", "domain": $ROS_DOMAIN_ID,
 "fastdds_profile": "${FASTRTPS_DEFAULT_PROFILES_FILE:-}"}
EOF
say "link down at sim t = $t s, up again after $(awk -v a="$t_down" -v b="$t_up" 'BEGIN { printf "%.2f", b - a }') s"

set +e
wait "$mon_pid"
mon=$?
set -e
t1=$(date +%s.%N)
# the monitor (started last) is done and reaped: stop the rest, the recorder last
unset 'pids[-1]' 'names[-1]'
ports_gu=$(ip netns exec "$ns_gu" ss -ulpn 2>/dev/null || true)
echo "$ports_gu" >"$out/logs/udp_ports_gu.txt"
ip netns exec "$ns_ctl" ss -ulpn >"$out/logs/udp_ports_ctl.txt" 2>/dev/null || true
stop_all
sed 's/^/  /' "$out/logs/monitor.log" >&2

{
  printf '{'
  sep=""
  for n in "${!started[@]}"; do printf '%s"%s": %s' "$sep" "$n" "${started[$n]}"; sep=", "; done
  printf '}\n'
} >"$out/logs/started.json"
wall=$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')
set +e
python -m kite_gu.apps.bag_metrics "$out/bag" --out "$out/metrics.json" --cycles "$cycles" \
  --wall-time "$wall" >"$out/logs/bag_metrics.log" 2>&1
metrics=$?
python "$probe" report --gu "$out/logs/probe_gu.jsonl" --ctl "$out/logs/probe_ctl.jsonl" \
  --cut-down "$t_down" --cut-up "$t_up" --cut-sim "$t" --metrics "$out/metrics.json" \
  --started "$out/logs/started.json" --out "$out/report.json"
rep=$?
set -e
cat "$out/logs/bag_metrics.log" >&2
say "bag $out/bag, report $out/report.json, logs $out/logs/"

ok=1
if [[ $mon -ne 0 && ! ( $mon -eq 3 && -n "$max_sim_time" ) ]]; then
  say "the run did not finish (monitor exit $mon)"; ok=0
fi
[[ $rep -eq 0 ]] || { say "no report"; ok=0; }
if ! python - "$out/report.json" <<'EOF'
import json, sys
r = json.load(open(sys.argv[1]))
gu, ctl = r["flow"]["gu_side"], r["flow"]["ctl_side"]
need = [(gu, "/gu/steering_cmd"), (gu, "/gu/main_drum_cmd"), (ctl, "/clock")]
bad = [t for side, t in need if t in side and side[t].get("resumed_after_up") is None]
missing = [t for side, t in need if t not in side]
if missing:
    print(f"[netns] no gap over the cut on {missing}: the cut did not stop them", file=sys.stderr)
if bad:
    print(f"[netns] {bad} did not come back after the cut", file=sys.stderr)
sys.exit(1 if bad or missing else 0)
EOF
then
  ok=0
fi
if [[ -z "$max_sim_time" && $metrics -ne 0 ]]; then
  say "bag metrics: not every cycle complete within the safety bounds (exit $metrics)"; ok=0
fi
[[ $ok -eq 1 ]] || exit 1
exit 0
