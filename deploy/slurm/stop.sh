#!/usr/bin/env bash
# Stops the cluster that deploy/slurm/start.sh DIR started: the pids recorded
# in DIR/pids and nothing else (SIGTERM, then SIGKILL after 10 s), then
# removes DIR/pids. The directory itself (logs, state) is left to the caller.
#
# A recorded pid is signalled only while it is still the daemon start.sh
# started: its command name is the one recorded (slurmctld, slurmd) and its
# environment has SLURM_CONF=DIR/slurm.conf. A pid that has since been reused
# by another process is left alone (and said so).
set -euo pipefail
dir="${1:?usage: stop.sh STATE_DIR}"
[ -f "$dir/pids" ] || { echo "stop.sh: no $dir/pids" >&2; exit 0; }
conf="$(cd "$dir" && pwd)/slurm.conf"

# ours NAME PID: true while PID is the NAME daemon of this directory
ours() {
  local name="$1" pid="$2" comm
  comm="$(cat "/proc/$pid/comm" 2>/dev/null)" || return 1
  [ "$comm" = "$name" ] || return 1
  tr '\0' '\n' <"/proc/$pid/environ" 2>/dev/null | grep -qxF "SLURM_CONF=$conf"
}

pids=""
while read -r name pid; do
  [ -n "${pid:-}" ] || continue
  if ours "$name" "$pid"; then
    pids="$pids $pid"
  elif [ -d "/proc/$pid" ]; then
    echo "stop.sh: pid $pid is no longer $name of $dir (now: $(tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null)); not signalled" >&2
  fi
done <"$dir/pids"
for p in $pids; do kill -TERM "$p" 2>/dev/null || true; done
alive=""
for _ in $(seq 1 100); do
  alive=""
  for p in $pids; do kill -0 "$p" 2>/dev/null && alive="$alive $p"; done
  [ -z "$alive" ] && break
  sleep 0.1
done
# still ours after 10 s (the pid cannot have been reused while it lived)
for p in $alive; do kill -KILL "$p" 2>/dev/null || true; done
rm -f "$dir/pids"
