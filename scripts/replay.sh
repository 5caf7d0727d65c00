#!/usr/bin/env bash
# Replay regression: play the ground-unit sensor topics of a recorded run into a live
# estimator_node + controller_node (no simulator) and compare their outputs with the recorded
# ones, stamp by stamp (kite_gu.graph.replay; `--help` lists the options).
#
#   scripts/replay.sh BAG [--params FILE] [--rate R] [--out DIR] [--tol T]
#
# Exit 0 when every recorded /gu/steering_cmd and /estimator/estimate is reproduced within T
# (default 1e-9); 1 when they differ; 2 on bad input.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$REPO/scripts/setup.sh"
# shellcheck disable=SC1091
source "$REPO/env.sh"
exec python -m kite_gu.graph.replay --default-out "$REPO/out/replay" "$@"
