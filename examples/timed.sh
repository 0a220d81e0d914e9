#!/usr/bin/env bash
# timed.sh [-a CODE] LOG LABEL COMMAND [ARGS...]: runs the command (its stdout and stderr pass
# through) and, when it succeeds, appends "LABEL SECONDS PEAK-RSS-KB" to LOG (a stage-time log
# that stage-times.sh summarises). -a CODE also accepts that exit code (e.g. 4, "not
# converged", for a stage whose best result is good enough). The peak memory needs GNU time
# (/usr/bin/time); without it, 0.
set -euo pipefail
accept=0
if [ "${1:-}" = -a ]; then
  accept=$2
  shift 2
fi
log=$1 label=$2
shift 2
status=0
if [ -x /usr/bin/time ]; then
  measure=$(mktemp)
  trap 'rm -f "$measure"' EXIT
  /usr/bin/time -f '%e %M' -o "$measure" "$@" || status=$?
  [ "$status" -eq 0 ] || [ "$status" -eq "$accept" ] || exit "$status"
  read -r seconds peak < <(tail -n 1 "$measure")
else
  start=$EPOCHREALTIME
  "$@" || status=$?
  [ "$status" -eq 0 ] || [ "$status" -eq "$accept" ] || exit "$status"
  seconds=$(LC_ALL=C awk -v a="$start" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.2f", b - a }')
  peak=0
fi
echo "$label $seconds $peak" >> "$log"
