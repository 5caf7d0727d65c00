#!/usr/bin/env bash
# The whole test suite: set-up (idempotent), then ruff lint, ruff format check and pytest.
#   scripts/test.sh            the whole suite (what CI runs, .ci/run): everything but the graph
#                              flights and fault matrix (tests/graph/, marker `graph`) on three
#                              pytest-xdist workers (each with its own ROS domains,
#                              tests/rosutil.py), then the graph flights on two (a lockstep
#                              graph keeps about 1.4-1.7 of the two cores busy; two of them
#                              side by side 1.8: docs/benchmarks.md)
#   scripts/test.sh --quick    lint and the first of the two: the edit loop, under 2 minutes
#                              on 2 cores (2026-12-25; 3 to 5.5 on a slower machine before)
# Both stages hand out whole modules (--dist loadfile) longest first: tests/conftest.py orders
# them (LONG_FIRST) and --no-loadscope-reorder keeps that order.
# Other arguments go to pytest, e.g. `scripts/test.sh -m "not slow" -k core`.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$REPO/scripts/setup.sh"
# shellcheck disable=SC1091
source "$REPO/env.sh"

# Keep DDS traffic on this machine, and let parallel runs not see each other.
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((RANDOM % 100 + 1))}"
echo "[test] ROS_DOMAIN_ID=$ROS_DOMAIN_ID ROS_AUTOMATIC_DISCOVERY_RANGE=$ROS_AUTOMATIC_DISCOVERY_RANGE" >&2

cd "$REPO"
quick=0
if [[ "${1:-}" == "--quick" ]]; then
  shift
  quick=1
fi
failed=()

echo "[test] ruff check ." >&2
ruff check . || failed+=("ruff check")

echo "[test] ruff format --check ." >&2
ruff format --check . || failed+=("ruff format --check (fix with: ruff format .)")

# pytest_stage NAME ARGS...: one pytest run; its exit code 5 (nothing collected) is noted in
# `empty` (the user's own -k or -m may leave one stage empty: only both empty is a failure)
empty=()
pytest_stage() {
  local name="$1"
  shift
  echo "[test] ($name) python -m pytest $*" >&2
  local rc=0
  python -m pytest "$@" || rc=$?
  if [[ $rc -eq 5 ]]; then
    empty+=("$name")
  elif [[ $rc -ne 0 ]]; then
    failed+=("pytest, $name (exit code $rc)")
  fi
}

# A marker expression of the user's own (-m EXPR) is combined with each stage's, not replaced
# by it (pytest keeps only the last -m).
user_m=""
args=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    -m)
      user_m="${2:?-m needs a marker expression}"
      shift 2
      ;;
    -m?*) user_m="${1#-m}"; shift ;;
    *) args+=("$1"); shift ;;
  esac
done
with_user_m() { if [[ -n "$user_m" ]]; then echo "($user_m) and ($1)"; else echo "$1"; fi; }

stages=1
pytest_stage "not graph" -m "$(with_user_m "not graph")" -n 3 --dist loadfile --no-loadscope-reorder ${args[@]+"${args[@]}"}
if [[ $quick -eq 0 ]]; then
  stages=2
  pytest_stage "graph" -m "$(with_user_m graph)" -n 2 --dist loadfile --no-loadscope-reorder ${args[@]+"${args[@]}"}
fi
if [[ ${#empty[@]} -eq $stages ]]; then
  echo "[test] error: pytest collected no tests (exit code 5); that counts as a failure." >&2
  failed+=("pytest (no tests collected)")
fi

if [[ ${#failed[@]} -gt 0 ]]; then
  printf '[test] FAILED: %s\n' "${failed[@]}" >&2
  exit 1
fi
echo "[test] all checks passed" >&2
