#!/usr/bin/env bash
# The node graph split over two network namespaces ("hosts") joined by a veth pair, and the
# link between them cut for a while during the flight. kite_gu.graph.netns_split sets up the
# namespaces, starts, watches and stops the processes and deletes the namespaces on every exit;
# `--help` lists the options.
#
#   sudo scripts/netns_split.sh [--out DIR] [--cycles N] [--cut-at SIM_S] [--cut-duration S]
#       [--cut-side gu|ctl] [--max-sim-time S] [--net A.B.C] [--fastdds-profile FILE]
#       [--capture] [--set KEY=VALUE ...]
#
# Needs root and `ip netns`. Exit 0 when the run finished and commands and samples flowed
# again after the cut, 1 when not, 2 on bad options, 4 when network namespaces cannot be made
# here, 130 when interrupted.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$REPO/scripts/setup.sh"
# shellcheck disable=SC1091
source "$REPO/env.sh"
exec python -m kite_gu.graph.netns_split --default-out "$REPO/out/netns_split" "$@"
