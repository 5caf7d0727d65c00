#!/usr/bin/env bash
# Reproduce the simulation results of the paper (sec:results) with the in-process closed loop
# (sweeps in parallel, progress bar with the time left on stderr), then one power cycle per
# retraction controller through the node graph (scripts/full_cycle.sh, analysed from the bags):
# writes DIR/report.md (every claim: the paper's value, the measured one, whether it holds),
# DIR/claims.json, CSV and PNG files, DIR/graph_*/ and prints the claims table.
# Usage: scripts/reproduce_paper.sh --out DIR [--quick] [--jobs N] [--scheduler ADDRESS]
# [--no-graph]   (arguments go to `python -m kite_gu.apps.reproduce --graph`; --scheduler: the
# sweep on a running Dask cluster, docs/analysis.md). Runs scripts/setup.sh first (quietly) if
# env.sh is missing.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [[ ! -f "$REPO/env.sh" ]]; then
  log="$(mktemp)"
  if ! bash "$REPO/scripts/setup.sh" >"$log" 2>&1; then
    cat "$log" >&2
    rm -f "$log"
    echo "[reproduce] error: scripts/setup.sh failed (output above)" >&2
    exit 1
  fi
  rm -f "$log"
fi
# shellcheck disable=SC1091
source "$REPO/env.sh"
exec python -m kite_gu.apps.reproduce --graph "$@"
