#!/usr/bin/env bash
# The whole test suite: set-up (idempotent), then ruff lint, ruff format check and pytest.
#   scripts/test.sh            the whole suite (what CI runs, .ci/run)
#   scripts/test.sh --quick    lint and everything but the graph flights and fault matrix
#                              (tests/graph/, marker `graph`) on three pytest-xdist workers
#                              (each with its own ROS domains, tests/rosutil.py): the edit loop,
#                              under 3 minutes on 2 cores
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
quick=()
if [[ "${1:-}" == "--quick" ]]; then
  shift
  quick=(-m "not graph" -n 3 --dist loadfile)
fi
failed=()

echo "[test] ruff check ." >&2
ruff check . || failed+=("ruff check")

echo "[test] ruff format --check ." >&2
ruff format --check . || failed+=("ruff format --check (fix with: ruff format .)")

echo "[test] python -m pytest ${quick[*]} $*" >&2
rc=0
python -m pytest "${quick[@]}" "$@" || rc=$?
if [[ $rc -eq 5 ]]; then
  echo "[test] error: pytest collected no tests (exit code 5); that counts as a failure." >&2
  failed+=("pytest (no tests collected)")
elif [[ $rc -ne 0 ]]; then
  failed+=("pytest (exit code $rc)")
fi

if [[ ${#failed[@]} -gt 0 ]]; then
  printf '[test] FAILED: %s\n' "${failed[@]}" >&2
  exit 1
fi
echo "[test] all checks passed" >&2
