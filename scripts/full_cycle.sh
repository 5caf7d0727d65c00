#!/usr/bin/env bash
# Fly full power cycles through the ROS 2 node graph, each node its own process, and record
# everything to a bag. No launch system: kite_gu.graph.full_cycle starts, watches and stops the
# processes; `--help` lists the options (the scenario options of scripts/run.sh plus the
# graph's own).
#
#   scripts/full_cycle.sh [--help] [SCENARIO OPTIONS] [--realtime] [--compression none|zstd]
#       [--compose] [--max-sim-time S] [--out DIR]
#
# Leaves DIR/bag/ (rosbag2, MCAP), DIR/metrics.json, DIR/params.yaml, DIR/logs/*.log. Exit 0
# only if every cycle completed within the safety bounds, 1 if not, 2 on a bad option.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$REPO/scripts/setup.sh"
# shellcheck disable=SC1091
source "$REPO/env.sh"
exec python -m kite_gu.graph.full_cycle --default-out "$REPO/out/full_cycle" "$@"
