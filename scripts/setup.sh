#!/usr/bin/env bash
# One idempotent set-up of the project:
#   1. pick a Python (3.10-3.12): $PYTHON, else the first working python3.12, python3.11,
#      python3.10, python3;
#   2. create the venv at $KITE_VENV (default <repo>/.venv) and upgrade pip once;
#   3. pip install -r requirements.txt, only when the file changed since the last install;
#   4. colcon build --symlink-install in ros2_ws/, only when the package metadata changed
#      (or ros2_ws/install is missing);
#   5. write <repo>/env.sh (source it to get the venv + the ROS workspace);
#   6. compile the plant's numba kernels into their cache (python -m kite_gu.core.warm), only
#      when their sources or the requirements changed: else every process of a fresh clone's
#      first minute (the test workers, their nodes) compiles its own copy, about 15 s of CPU.
# A run with nothing to do takes well under a second. Progress goes to stderr; pip and colcon
# output goes to $KITE_VENV/kite-setup.log and is printed when a step fails.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="$REPO/ros2_ws"
REQ="$REPO/requirements.txt"
SUPPORTED="3.10, 3.11 and 3.12"

say() { printf '[setup] %s\n' "$*" >&2; }
die() {
  local code="$1"
  shift
  printf '[setup] error: %s\n' "$*" >&2
  exit "$code"
}

# --- 1. interpreter -------------------------------------------------------------------------
py_version() { "$1" -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null; }
version_ok() { case "$1" in 3.10 | 3.11 | 3.12) return 0 ;; *) return 1 ;; esac; }
usage_hint() {
  printf '[setup] supported Python versions: %s. Pick one with e.g.\n' "$SUPPORTED" >&2
  printf '[setup]   PYTHON=python3.12 %s\n' "$0" >&2
  printf '[setup]   PYTHON=/path/to/python3.11 %s\n' "$0" >&2
}

if [[ -n "${PYTHON:-}" ]]; then
  PY="$PYTHON"
  if ! PYVER="$(py_version "$PY")"; then
    say "error: PYTHON=$PY does not run:"
    "$PY" -c 'import sys' 2>&1 | head -n 5 | sed 's/^/[setup]   | /' >&2 || true
    usage_hint
    exit 2
  fi
else
  PY=""
  for cand in python3.12 python3.11 python3.10 python3; do
    # `command -v` is not enough: a pyenv shim exists for versions that are not selected.
    if command -v "$cand" >/dev/null 2>&1 && PYVER="$(py_version "$cand")"; then
      PY="$cand"
      break
    fi
  done
  if [[ -z "$PY" ]]; then
    say "error: no Python found (tried python3.12, python3.11, python3.10, python3)."
    usage_hint
    exit 2
  fi
fi
if ! version_ok "$PYVER"; then
  say "error: $PY is Python $PYVER; this project supports Python $SUPPORTED only"
  say "(the pinned ROS 2 Jazzy / numpy / scipy wheels)."
  usage_hint
  exit 2
fi

# --- 2. venv ----------------------------------------------------------------------------------
VENV="${KITE_VENV:-$REPO/.venv}"
case "$VENV" in /*) ;; *) VENV="$PWD/$VENV" ;; esac
VPY="$VENV/bin/python"
LOG="$VENV/kite-setup.log"
PIP_STAMP="$VENV/.kite-pip-upgraded"
REQ_STAMP="$VENV/.kite-requirements.sha256"
BUILD_STAMP="$WS/install/.kite-build.sha256"

# Run a command with its output appended to $LOG; on failure print that output and stop.
run_logged() {
  local what="$1"
  shift
  local start
  start=$(($(stat -c %s "$LOG" 2>/dev/null || echo 0) + 1))
  printf '\n===== %s: %s\n$ %s\n' "$(date -Is)" "$what" "$*" >>"$LOG"
  if ! "$@" >>"$LOG" 2>&1; then
    say "error: $what failed; its output (full log: $LOG):"
    tail -c +"$start" "$LOG" | tail -n 200 >&2
    exit 1
  fi
}

if [[ -x "$VPY" ]]; then
  VENV_VER="$(py_version "$VPY" || true)"
  if [[ "$VENV_VER" != "$PYVER" ]]; then
    if [[ -n "${PYTHON:-}" || -z "$VENV_VER" ]]; then
      [[ -f "$VENV/pyvenv.cfg" ]] || die 1 "$VENV exists but is not a venv; remove it or set KITE_VENV."
      say "recreating $VENV with $PY (Python $PYVER; it had ${VENV_VER:-a broken Python})"
      rm -rf "$VENV"
    else
      # No explicit choice: keep the venv that exists (it was checked when it was made).
      PYVER="$VENV_VER"
      version_ok "$PYVER" || die 2 "$VENV has Python $PYVER; remove it or set PYTHON=..."
    fi
  fi
elif [[ -e "$VENV" && -n "$(ls -A "$VENV" 2>/dev/null)" && ! -f "$VENV/pyvenv.cfg" ]]; then
  die 1 "$VENV exists and is not a venv; remove it or set KITE_VENV to another path."
fi

if [[ ! -x "$VPY" ]]; then
  say "creating venv $VENV (Python $PYVER from $PY)"
  rm -f "$VENV/.kite-"* 2>/dev/null || true
  out="$("$PY" -m venv "$VENV" 2>&1)" || die 1 "python -m venv failed: $out"
fi
: >>"$LOG"

if [[ ! -f "$PIP_STAMP" ]]; then
  say "upgrading pip"
  run_logged "pip upgrade" "$VPY" -m pip install --upgrade pip
  : >"$PIP_STAMP"
fi

# --- 3. requirements --------------------------------------------------------------------------
req_hash="$(sha256sum "$REQ" | cut -d' ' -f1)"
if [[ "$(cat "$REQ_STAMP" 2>/dev/null || true)" != "$req_hash" ]]; then
  say "installing requirements.txt into the venv (about a minute the first time)"
  rm -f "$REQ_STAMP"
  run_logged "pip install -r requirements.txt" "$VPY" -m pip install -r "$REQ"
  printf '%s\n' "$req_hash" >"$REQ_STAMP"
fi

# --- 4. colcon build --------------------------------------------------------------------------
# What a rebuild depends on: the package metadata (a new module file does not need one: the
# symlink install points at the source tree), plus the venv and its requirements.
build_hash() {
  {
    printf 'venv=%s python=%s req=%s\n' "$VENV" "$PYVER" "$req_hash"
    if [[ -d "$WS/src" ]]; then
      (cd "$WS/src" && find . \( -name .git -o -name __pycache__ \) -prune -o -type f \
        \( -name package.xml -o -name setup.py -o -name setup.cfg -o -name COLCON_IGNORE \
        -o -path '*/resource/*' -o -path '*/config/*' \) -print0 |
        LC_ALL=C sort -z | xargs -0 -r sha256sum)
    fi
  } | sha256sum | cut -d' ' -f1
}
b_hash="$(build_hash)"
if [[ ! -f "$WS/install/setup.bash" || "$(cat "$BUILD_STAMP" 2>/dev/null || true)" != "$b_hash" ]]; then
  say "colcon build --symlink-install in ros2_ws/"
  rm -f "$BUILD_STAMP" # a failed build must not look up to date after a revert
  # colcon uses the Python it runs under for setup.py: make that the venv's.
  run_logged "colcon build" env -C "$WS" \
    -u COLCON_PREFIX_PATH -u AMENT_PREFIX_PATH -u PYTHONPATH \
    VIRTUAL_ENV="$VENV" PATH="$VENV/bin:$PATH" \
    "$VENV/bin/colcon" --log-base log build --symlink-install \
    --base-paths src --build-base build --install-base install \
    --event-handlers console_cohesion+ desktop_notification- terminal_title-
  printf '%s\n' "$b_hash" >"$BUILD_STAMP"
fi

# --- 5. env.sh --------------------------------------------------------------------------------
env_text="$(
  cat <<EOF
# Generated by scripts/setup.sh (git-ignored); do not edit, re-run the script instead.
# Usage: source env.sh   (bash or zsh)
_kite_repo=$(printf '%q' "$REPO")
_kite_venv=$(printf '%q' "$VENV")
EOF
  cat <<'EOF'
_kite_opts="$-"
set +u
# shellcheck disable=SC1091
. "$_kite_venv/bin/activate"
if [ -n "${ZSH_VERSION:-}" ]; then
  . "$_kite_repo/ros2_ws/install/setup.zsh"
else
  . "$_kite_repo/ros2_ws/install/setup.bash"
fi
# The ROS packages from PyPI (rclpy, *_msgs, rmw) are in the venv's ament index.
case ":${AMENT_PREFIX_PATH:-}:" in
  *":$_kite_venv:"*) ;;
  *) export AMENT_PREFIX_PATH="${AMENT_PREFIX_PATH:+$AMENT_PREFIX_PATH:}$_kite_venv" ;;
esac
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# A ros2 command (the subset of kite_gu.ros2cli) unless a real one is installed.
if ! command -v ros2 >/dev/null 2>&1; then
  export PATH="$_kite_repo/scripts/bin:$PATH"
fi
case "$_kite_opts" in *u*) set -u ;; esac
unset _kite_repo _kite_venv _kite_opts
EOF
)"
if [[ "$(cat "$REPO/env.sh" 2>/dev/null || true)" != "$env_text" ]]; then
  printf '%s\n' "$env_text" >"$REPO/env.sh"
  say "wrote env.sh (source it to use the venv and the workspace)"
fi

# --- 6. the numba kernels' cache (beside their sources, or $NUMBA_CACHE_DIR) -----------------
WARM_STAMP="$WS/install/.kite-warm.sha256"
KERNELS="$WS/src/kite_gu/kite_gu/core"
w_hash="$(
  {
    printf 'req=%s numba_cache=%s\n' "$req_hash" "${NUMBA_CACHE_DIR:-}"
    sha256sum "$KERNELS/model.py" "$KERNELS/frames.py"
  } | sha256sum | cut -d' ' -f1
)"
if [[ "$(cat "$WARM_STAMP" 2>/dev/null || true)" != "$w_hash" ]]; then
  say "compiling the plant's numba kernels into their cache (about 20 s, once)"
  rm -f "$WARM_STAMP"
  # shellcheck disable=SC2016
  run_logged "numba kernels" bash -c '. "$1/env.sh" && python -m kite_gu.core.warm' _ "$REPO"
  printf '%s\n' "$w_hash" >"$WARM_STAMP"
fi
