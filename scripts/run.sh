#!/usr/bin/env bash
# The main job: set-up (idempotent), then the installed console script, exactly as
# `ros2 run kite_gu cycles "$@"` would run it on a full ROS 2 install.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$REPO/scripts/setup.sh"
# shellcheck disable=SC1091
source "$REPO/env.sh"

prefix="$(python -c "from ament_index_python.packages import get_package_prefix
print(get_package_prefix('kite_gu'))")"
exe="$prefix/lib/kite_gu/cycles"
if [[ ! -x "$exe" ]]; then
  echo "[run] error: $exe not found; is the cycles entry point in ros2_ws/src/kite_gu/setup.py?" >&2
  exit 1
fi
exec "$exe" "$@"
