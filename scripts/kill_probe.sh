#!/usr/bin/env bash
# Probe of the DDS transport under kill faults: a writer process SIGKILLed and started again,
# over and over, and whether the long-lived reader still hears each new one
# (kite_gu.graph.kill_probe; `--help` lists the options).
#
#   scripts/kill_probe.sh [--transport shm|udp] [--minutes M] [--kills N]
#
# Exit 0 when every writer was heard, 1 when one was not (a deaf kill), 2 on a bad option.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$REPO/scripts/setup.sh"
# shellcheck disable=SC1091
source "$REPO/env.sh"
exec python -m kite_gu.graph.kill_probe "$@"
