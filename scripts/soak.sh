#!/usr/bin/env bash
# Soak run: many power cycles in lockstep with turbulence through the node graph, sampling the
# memory (RSS) of every node process, then checking that the bag is complete
# (kite_gu.graph.soak; `--help` lists the options).
#
#   scripts/soak.sh [--cycles N] [--turbulence I] [--seed S] [--out DIR] [-- FULL_CYCLE_OPTIONS...]
#
# Leaves DIR/ as full_cycle.sh does plus DIR/memory.csv and DIR/soak.json. Exit 0 when every
# cycle completed, no deadline was missed, the bag is complete and no node's memory grew by
# more than 10 %.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$REPO/scripts/setup.sh"
# shellcheck disable=SC1091
source "$REPO/env.sh"
exec python -m kite_gu.graph.soak --default-out "$REPO/out/soak" "$@"
