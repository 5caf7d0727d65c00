#!/usr/bin/env bash
# An optimized settings schedule against the paper's settings and today's defaults, flown
# through the node graph at several winds on seeds the optimization did not use (or
# --in-process). Set-up as scripts/run.sh; `--help` lists the options (docs/optimization.md).
#
#   scripts/compare_settings.sh --schedule DIR/schedule.yaml [--winds 4.6,5,6] [--seeds 5,6]
#
# Leaves OUT/compare.md, OUT/compare.json, OUT/power_per_wind.png and each flight's run
# directory; the same command again flies only what is missing.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$REPO/scripts/setup.sh"
# shellcheck disable=SC1091
source "$REPO/env.sh"
exec python -m kite_gu.apps.compare_settings "$@"
