#!/usr/bin/env bash
# timed.sh LOG LABEL COMMAND [ARGS...]: runs the command (its stdout and stderr pass through)
# and, when it succeeds, appends "LABEL SECONDS PEAK-RSS-KB" to LOG (a stage-time log that
# stage-times.sh summarises). The peak memory needs GNU time (/usr/bin/time); without it, 0.
set -euo pipefail
log=$1 label=$2
shift 2
if [ -x /usr/bin/time ]; then
  measure=$(mktemp)
  trap 'rm -f "$measure"' EXIT
  /usr/bin/time -f '%e %M' -o "$measure" "$@"
  read -r seconds peak < "$measure"
else
  start=$EPOCHREALTIME
  "$@"
  seconds=$(LC_ALL=C awk -v a="$start" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.2f", b - a }')
  peak=0
fi
echo "$label $seconds $peak" >> "$log"
