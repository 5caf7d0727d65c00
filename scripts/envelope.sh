#!/usr/bin/env bash
# The operating envelope, measured: power cycles flown in-process over winds, directions, sides,
# turbulence and reel-in speeds with both retraction controllers, each cell judged against the
# targets (with a physical reason where it fails). Set-up as scripts/run.sh, then
# `python -m kite_gu.apps.envelope "$@"`; `--help` lists the options.
#
#   scripts/envelope.sh --out DIR [--quick] [--jobs N] [--wind-speeds 3,5] ...
#   (--scheduler tcp://HOST:PORT: the cells on a running Dask cluster, docs/analysis.md)
#
# Leaves DIR/envelope.csv, DIR/envelope.md, DIR/envelope.json and DIR/heat_*.png.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$REPO/scripts/setup.sh"
# shellcheck disable=SC1091
source "$REPO/env.sh"
exec python -m kite_gu.apps.envelope "$@"
