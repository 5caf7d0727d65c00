#!/usr/bin/env bash
# Power-cycle optimization at one wind: CMA-ES over the ground unit's settings (reel-out law,
# traction targets, line range, reel-in speed, theta_ref, the transition's reel-in ramp), each
# setting flown in-process over turbulence seeds, on a local Dask cluster (or --scheduler
# ADDR). Set-up as scripts/run.sh, then the installed `optimize` entry point; `--help` lists
# the options (docs/optimization.md).
#
#   scripts/optimize.sh --wind-speed 5 --out DIR [--seeds 3] [--generations 20] [--jobs 2]
#   scripts/optimize.sh --schedule [3,4,...,10] --out DIR ...   # a search per wind, a schedule
#
# Leaves DIR/journal.jsonl (the same command again resumes from it), DIR/best.json and
# DIR/best.params.yaml; with --schedule DIR/w<W>/ per wind and DIR/schedule.yaml (for
# --schedule of scripts/run.sh and scripts/full_cycle.sh).
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$REPO/scripts/setup.sh"
# shellcheck disable=SC1091
source "$REPO/env.sh"
exec python -m kite_gu.apps.optimize "$@"
