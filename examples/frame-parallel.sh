#!/usr/bin/env bash
# frame-parallel.sh [-j JOBS] [-n PIECES] [-S HOSTS] [-a CODE] INPUT OUTPUT -- COMMAND [ARGS...]
#
# Scale-out for the frame-parallel stages (prolongate, lta-reconstruct): splits the frames of
# INPUT into PIECES ranges of frame times (fstack select --times), runs
#     COMMAND ARGS... PIECE -o PIECE-OUTPUT
# for every piece with GNU parallel (JOBS at a time; on the ssh hosts HOSTS, which must see this
# folder at the same path), and joins the outputs in order with fstack cat into OUTPUT.
# An argument @STACK is replaced, for each piece, by STACK's frames at that piece's times (for
# per-frame reference or initial-guess stacks). Frames come out bit-identical to a single run;
# only the provenance differs. -a CODE accepts that exit code from a piece as timed.sh does
# (e.g. 4: lta-reconstruct wrote its best shells for frames that did not converge): the pieces
# are joined, the pieces that exited CODE are named, and the script exits 0.
#
#   frame-parallel.sh -j 4 -n 8 coarse-path.fs fine-path.fs -- prolongate --fine keys.fs
#   frame-parallel.sh spline.lta path.fs -- lta-reconstruct --reference @ref.fs --init @init.fs
#   frame-parallel.sh spline.lta path.fs -- lta-reconstruct --reference spline.lta --init @init.fs
# (the second for a spline with the constant reference: a piece may not hold its keyframe, so
# every piece takes it from the whole spline)
set -euo pipefail
jobs=2 pieces=2 hosts= accept=
while getopts j:n:S:a: option; do
  case $option in
    j) jobs=$OPTARG ;;
    n) pieces=$OPTARG ;;
    S) hosts=$OPTARG ;;
    a) accept=$OPTARG ;;
    *) echo "usage: frame-parallel.sh [-j JOBS] [-n PIECES] [-S HOSTS] [-a CODE] INPUT OUTPUT -- COMMAND..." >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
[ $# -ge 4 ] && [ "$3" = "--" ] || { echo "usage: frame-parallel.sh [-j JOBS] [-n PIECES] [-S HOSTS] [-a CODE] INPUT OUTPUT -- COMMAND..." >&2; exit 2; }
input=$1 output=$2
shift 3
work=$(mktemp -d "$(dirname "$output")/.frame-parallel.XXXXXX")
trap 'rm -rf "$work"' EXIT

# Step 1: the input's frame times, cut into contiguous pieces.
mapfile -t times < <(fstack info --json "$input" | grep -o '"time": -\{0,1\}[0-9]*' | awk '{print $2}')
count=${#times[@]}
[ "$count" -gt 0 ] || { echo "frame-parallel.sh: $input has no frames" >&2; exit 3; }
[ "$pieces" -le "$count" ] || pieces=$count

# Step 2: one input piece, the matching pieces of @stacks, and one command line per piece.
outputs=()
for ((p = 0; p < pieces; ++p)); do
  range=${times[p * count / pieces]}:${times[(p + 1) * count / pieces - 1]}
  fstack select --times "$range" "$input" -o "$work/in-$p.fs"
  command=()
  for argument in "$@"; do
    if [[ $argument == @* ]]; then
      piece="$work/aux-$p-${#command[@]}.fs"
      fstack select --times "$range" "${argument#@}" -o "$piece"
      command+=("$piece")
    else
      command+=("$argument")
    fi
  done
  command+=("$work/in-$p.fs" -o "$work/out-$p.fs")
  printf '%q ' "${command[@]}" > "$work/run-$p.sh"
  if [ -n "$accept" ]; then
    printf '|| { status=$?; [ "$status" -ne %q ] || { echo %q > %q; exit 0; }; exit "$status"; }\n' \
      "$accept" "$range" "$work/accepted-$p" >> "$work/run-$p.sh"
  fi
  outputs+=("$work/out-$p.fs")
done

# Step 3: run the pieces, stop at the first failure, join in order.
parallel_options=(--will-cite --halt now,fail=1 -j "$jobs")
[ -z "$hosts" ] || parallel_options+=(-S "$hosts" --workdir "$PWD")
printf '%s\n' "$work"/run-*.sh | parallel "${parallel_options[@]}" bash {}
fstack cat "${outputs[@]}" -o "$output"
accepted=$(cat "$work"/accepted-* 2> /dev/null | sort -n | tr '\n' ' ') || true
[ -z "$accepted" ] || echo "frame-parallel.sh: the pieces at times ${accepted% } exited $accept (accepted)" >&2
