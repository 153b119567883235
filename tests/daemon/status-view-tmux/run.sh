#!/usr/bin/env bash
# demtrackd's status view in a real terminal (tmux) at 60x20, 80x24 and
# 160x50: the view fits the terminal (no row wraps, the header stays) and
# log lines printed while it runs — the start-up lines and a SIGHUP's
# reload line — stay above it in the scrollback instead of being drawn
# over, with one view on screen, below the last log line.
#
# usage: run.sh DEMTRACKD WORKDIR      exit 77 (skipped) without tmux
set -euo pipefail
demtrackd=$1
work=$2
command -v tmux >/dev/null || { echo "tmux not installed (scripts/install-deps)"; exit 77; }
rm -rf "$work"
mkdir -p "$work"
sock="demtrack-view-$$"
tmx() { tmux -L "$sock" -f "$work/tmux.conf" "$@"; }
pid=""
# demtrackd takes the SIGHUP of a closing terminal for a reload: stop it
# first, then the terminal.
cleanup() {
  if [[ -n "$pid" ]]; then kill -TERM "$pid" 2>/dev/null || true; fi
  tmx kill-server 2>/dev/null || true
}
trap cleanup EXIT
# No status bar: the pane is the whole terminal.
printf 'set -g status off\nset -g history-limit 5000\n' >"$work/tmux.conf"
cat >"$work/station.toml" <<TOML
[source]
kind = "simulated"

[status]
socket = "$work/status.sock"
terminal = true
TOML

fail() {
  echo "FAIL ($size): $1"
  echo "--- screen and scrollback:"
  cat "$work/capture.txt"
  exit 1
}

# The whole scrollback and screen, wrapped rows joined (-J): a view row
# that wrapped would come back as one row longer than the terminal.
capture() { tmx capture-pane -p -J -S - -t view >"$work/capture.txt"; }

# Polls the pane until `grep -c PATTERN` reaches COUNT; the limit only
# keeps a broken build from hanging the suite.
wait_for() {
  local pattern=$1 count=$2 what=$3
  for _ in $(seq 1 300); do
    capture
    if [[ $(grep -c -E -- "$pattern" "$work/capture.txt" || true) -ge $count ]]; then return 0; fi
    sleep 0.1
  done
  fail "never saw $what"
}

header='^demtrackd [^ ]+  simulated  up '
for size in 60x20 80x24 160x50; do
  cols=${size%x*}
  rows=${size#*x}
  tmx new-session -d -s view -x "$cols" -y "$rows" "exec '$demtrackd' -c '$work/station.toml'"
  pid=$(tmx display-message -p -t view '#{pane_pid}')
  wait_for "$header" 1 "the view"
  wait_for 'status at ' 1 "the start-up log"
  kill -HUP "$pid"
  wait_for 'SIGHUP: reloading' 1 "the first reload line"
  kill -HUP "$pid"
  wait_for 'SIGHUP: reloading' 2 "the second reload line"
  # The view is drawn again below the last log line.
  for _ in $(seq 1 300); do
    capture
    last_log=$(grep -n -E 'SIGHUP: reloading' "$work/capture.txt" | tail -1 | cut -d: -f1)
    first_view=$(grep -n -E "$header" "$work/capture.txt" | tail -1 | cut -d: -f1)
    [[ -n "$first_view" && "$first_view" -gt "$last_log" ]] && break
    sleep 0.1
  done

  # Exactly one view: none left behind above the log lines.
  views=$(grep -c -E "$header" "$work/capture.txt" || true)
  [[ "$views" -eq 1 ]] || fail "$views views in the scrollback (expected 1)"
  view_at=$(grep -n -E "$header" "$work/capture.txt" | cut -d: -f1)
  # Every log line kept, in order, above the view.
  prev=0
  for line in 'demtrackd running: simulated source' 'status at ' 'SIGHUP: reloading'; do
    at=$(grep -n -F -- "$line" "$work/capture.txt" | head -1 | cut -d: -f1)
    [[ -n "$at" ]] || fail "log line '$line' is gone"
    [[ "$at" -gt "$prev" && "$at" -lt "$view_at" ]] || fail "log line '$line' not above the view"
    prev=$at
  done
  [[ $(grep -c -F 'SIGHUP: reloading' "$work/capture.txt") -eq 2 ]] || fail "a reload line is gone"
  # The view fits: no row wider than the terminal, no taller than it less
  # the cursor's row, its second line (the figures) right below the header.
  tail -n +"$view_at" "$work/capture.txt" | sed -e :a -e '/^\n*$/{$d;N;ba' -e '}' >"$work/view.txt"
  view_rows=$(wc -l <"$work/view.txt")
  [[ "$view_rows" -ge 2 && "$view_rows" -le $((rows - 1)) ]] || fail "view is $view_rows rows"
  widest=$(python3 -c 'import sys; print(max(len(l.rstrip("\n")) for l in open(sys.argv[1], encoding="utf-8")))' "$work/view.txt")
  [[ "$widest" -le "$cols" ]] || fail "a view row is $widest columns wide"
  sed -n 2p "$work/view.txt" | grep -q '^frames [0-9]* @ ' || fail "no figures line under the header"

  kill -TERM "$pid"
  for _ in $(seq 1 300); do
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  kill -0 "$pid" 2>/dev/null && fail "demtrackd did not stop on SIGTERM"
  echo "ok $size: view of $view_rows rows, widest $widest columns, log lines above it"
done
