#!/usr/bin/env bash
# The DDS output's default scope, across a real link: in a private user
# and network namespace a veth pair joins this namespace (v0, 10.9.0.1) to
# a second one (v1, 10.9.0.2). A demtrackd with the default (loopback)
# DDS output is not discovered by `demtrack stations --interface v1` in
# the second namespace; the same daemon with interfaces = ["v0"] is (so
# the check can fail). Exit 77 (skipped) when user namespaces, ip or
# nsenter are not available.
#   run.sh DEMTRACKD DEMTRACK WORKDIR
set -euo pipefail
demtrackd=$1 demtrack=$2 work=$3

if [ "${DDS_SCOPE_INSIDE:-}" != 1 ]; then
  command -v ip >/dev/null && command -v nsenter >/dev/null && command -v unshare >/dev/null ||
    { echo "skipped: ip, nsenter or unshare missing"; exit 77; }
  unshare -rn true 2>/dev/null || { echo "skipped: no unprivileged user namespaces"; exit 77; }
  mkdir -p "$work"
  DDS_SCOPE_INSIDE=1 exec unshare -rn "$0" "$@"
fi

ip link set lo up
ip link add v0 type veth peer name v1
ip addr add 10.9.0.1/24 dev v0
ip link set v0 up
ip route add 224.0.0.0/4 dev v0
unshare -n sleep 120 &
peer=$!
pids=("$peer")
trap 'kill "${pids[@]}" 2>/dev/null || true' EXIT
for _ in $(seq 50); do  # until the second namespace exists
  [ "$(readlink /proc/$peer/ns/net)" != "$(readlink /proc/self/ns/net)" ] && break
  sleep 0.05
done
ip link set v1 netns "$peer"
in_peer() { nsenter -t "$peer" -n --preserve-credentials "$@"; }
in_peer ip link set lo up
in_peer ip addr add 10.9.0.2/24 dev v1
in_peer ip link set v1 up
in_peer ip route add 224.0.0.0/4 dev v1

fail=0
for scope in loopback open; do
  interfaces=""
  [ "$scope" = open ] && interfaces='interfaces = ["v0"]'
  cat >"$work/$scope.toml" <<TOML
[source]
kind = "simulated"
[status]
terminal = false
socket = "$work/$scope.sock"
[[output.dds]]
station = "scope_$scope"
domain = 42
lease_s = 2
$interfaces
TOML
  "$demtrackd" -c "$work/$scope.toml" --no-status-view --duration 60 --log-level warn &
  daemon=$!
  pids+=("$daemon")
  sleep 1
  listing=$(in_peer "$demtrack" stations --domain 42 --listen 2 --interface v1 2>/dev/null)
  echo "daemon with the $scope DDS scope, listed from the other namespace:"
  echo "$listing" | head -2
  if [ "$scope" = loopback ] && ! grep -q "^DDS domain 42: 0 stations" <<<"$listing"; then
    echo "FAIL: the loopback-only station was discovered from another interface"
    fail=1
  fi
  if [ "$scope" = open ] && ! grep -q "^scope_open " <<<"$listing"; then
    echo "FAIL: the station opened to v0 was not discovered there"
    fail=1
  fi
  kill "$daemon"
  wait "$daemon" || true
done
exit $fail
