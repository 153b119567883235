#!/usr/bin/env bash
# ctest driver: a `demtrack sim` session and a live demtrackd station
# (simulated devices, real time, frames recorded), both read back as
# Foxglove would by check-encodings.mjs (@mcap/core, protobufjs,
# @foxglove/schemas). Exit 77 (ctest: skipped) when node or the npm
# packages are missing: run scripts/install-npm-tools (scripts/install-deps does).
set -euo pipefail
demtrack=$1
demtrackd=$2
out=$3
here=$(cd "$(dirname "$0")" && pwd)
if ! command -v node >/dev/null 2>&1; then
  echo "recording encodings: SKIPPED: node not installed (scripts/install-deps)"
  exit 77
fi
for p in @mcap/core @mcap/support protobufjs @foxglove/schemas; do
  if [ ! -d "$here/node_modules/$p" ]; then
    echo "recording encodings: SKIPPED: npm package $p missing (run scripts/install-npm-tools)"
    exit 77
  fi
done
rm -rf "$out"
mkdir -p "$out"
cat >"$out/station.toml" <<TOML
[source]
kind = "simulated"

[recording]
enabled = true
path = "$out/station.mcap"
record_frames = true

[status]
socket = "$out/status.sock"
terminal = false
TOML
before=$(date +%s%N)
"$demtrack" sim -o "$out/sim.mcap" --duration 1 --plan two-pose
"$demtrackd" -c "$out/station.toml" --no-status-view --duration 2 --log-level warn
after=$(date +%s%N)
cd "$here"
node check-encodings.mjs "$before" "$after" "$out/sim.mcap" "$out/station.mcap"
