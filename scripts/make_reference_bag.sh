#!/usr/bin/env bash
# Re-record the committed reference bag, bags/reference/: one short power cycle (line 50 ->
# 90 m, the paper's wind of 5 m/s at the wing, elevation retraction controller, default seed)
# through the node graph, zstd-compressed. Run it when the estimator or controller changes on
# purpose (tests/graph/test_full_cycle.py replays this bag and expects the recorded decisions), and
# commit the result.
#
#   scripts/make_reference_bag.sh
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
bash "$REPO/scripts/full_cycle.sh" --cycles 1 --compression zstd \
  --set control.supervisor.max_length=90 --out "$tmp/run"
dest="$REPO/bags/reference"
rm -rf "$dest"
mkdir -p "$dest"
cp -r "$tmp/run/bag" "$dest/bag"
cp "$tmp/run/params.yaml" "$tmp/run/metrics.json" "$dest/"
du -sh "$dest/bag"
echo "make_reference_bag: wrote $dest (commit it)"
