#!/usr/bin/env bash
# ctest driver of the live view's browser test (check.mjs). Without node,
# the npm package or chromium it skips (exit 77) on a developer's machine
# and FAILS under CI=true, where scripts/install-deps installs all three.
set -euo pipefail
demtrackd=$1
demtrack=$2
out=$3
here=$(cd "$(dirname "$0")" && pwd)
missing=""
command -v node >/dev/null 2>&1 || missing="node"
[ -d "$here/node_modules/playwright-core" ] || missing="$missing playwright-core (scripts/install-npm-tools)"
[ -x "${CHROMIUM:-/usr/bin/chromium}" ] || missing="$missing chromium"
if [ -n "$missing" ]; then
  if [ "${CI:-}" = "true" ]; then
    echo "view browser test: FAILED: missing$missing; scripts/install-deps installs them"
    exit 1
  fi
  echo "view browser test: SKIPPED: missing$missing (scripts/install-deps)"
  exit 77
fi
rm -rf "$out"
mkdir -p "$out"
cd "$here"
exec node check.mjs "$demtrackd" "$demtrack" "$out"
