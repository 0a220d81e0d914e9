#!/usr/bin/env bash
# frame-parallel.sh [-j JOBS] [-n PIECES] [-k] [-S HOSTS] [-a CODE] INPUT OUTPUT -- COMMAND [ARGS...]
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
# are joined, the pieces that exited CODE are named, and the script exits 0. -k cuts only
# between keyframe cells (a keyframe with positions and the frames nearer to it than to any
# other; a tie goes to the earlier keyframe), as lta-reconstruct's marching needs: with
# --init-as candidate, or without --init, a frame's bits depend on its keyframe's cell. The
# pieces then hold whole cells, as near to PIECES equal ranges as the cells allow (a periodic
# stack's cells wrap around its ends, so -k refuses it).
#
#   frame-parallel.sh -j 4 -n 8 coarse-path.fs fine-path.fs -- prolongate --fine keys.fs
#   frame-parallel.sh spline.lta path.fs -- lta-reconstruct --reference @ref.fs --init @init.fs
#   frame-parallel.sh spline.lta path.fs -- lta-reconstruct --reference spline.lta --init @init.fs
#   frame-parallel.sh -k spline.lta path.fs -- lta-reconstruct --init @init.fs --init-as candidate
# (the second for a spline with the constant reference: a piece may not hold its keyframe, so
# every piece takes it from the whole spline)
set -euo pipefail
jobs=2 pieces=2 hosts= accept= cells=
while getopts j:n:kS:a: option; do
  case $option in
    j) jobs=$OPTARG ;;
    n) pieces=$OPTARG ;;
    k) cells=1 ;;
    S) hosts=$OPTARG ;;
    a) accept=$OPTARG ;;
    *) echo "usage: frame-parallel.sh [-j JOBS] [-n PIECES] [-k] [-S HOSTS] [-a CODE] INPUT OUTPUT -- COMMAND..." >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
[ $# -ge 4 ] && [ "$3" = "--" ] || { echo "usage: frame-parallel.sh [-j JOBS] [-n PIECES] [-k] [-S HOSTS] [-a CODE] INPUT OUTPUT -- COMMAND..." >&2; exit 2; }
input=$1 output=$2
shift 3
work=$(mktemp -d "$(dirname "$output")/.frame-parallel.XXXXXX")
trap 'rm -rf "$work"' EXIT

# Step 1: the input's frame times, cut into contiguous pieces: starts[p] is piece p's first
# frame index, starts[pieces] the frame count.
info=$(fstack info --json "$input")
mapfile -t times < <(grep -o '"time": -\{0,1\}[0-9]*' <<< "$info" | awk '{print $2}')
count=${#times[@]}
[ "$count" -gt 0 ] || { echo "frame-parallel.sh: $input has no frames" >&2; exit 3; }
[ "$pieces" -le "$count" ] || pieces=$count
starts=()
if [ -z "$cells" ]; then
  for ((p = 0; p <= pieces; ++p)); do starts+=($((p * count / pieces))); done
else
  grep -q '"period": null' <<< "$info" ||
    { echo "frame-parallel.sh: $input: -k: a periodic stack's keyframe cells wrap around its ends" >&2; exit 3; }
  # Where each cell after the first begins: after the midpoint between two keyframes.
  mapfile -t keys < <(grep '"index":' <<< "$info" | grep '"key": true' | grep '"blocks": "[A-Z,]*POSI' |
    grep -o '"time": -\{0,1\}[0-9]*' | awk '{print $2}')
  boundaries=()
  for ((k = 1, f = 0; k < ${#keys[@]}; ++k)); do
    while [ "$f" -lt "$count" ] && [ $((2 * times[f])) -le $((keys[k - 1] + keys[k])) ]; do f=$((f + 1)); done
    boundaries+=("$f")
  done
  # Each cut at the cell boundary nearest to an equal split, in order and without repeats.
  starts=(0)
  for ((p = 1; p < pieces; ++p)); do
    best=
    for b in "${boundaries[@]}"; do
      [ "$b" -gt "${starts[-1]}" ] && [ "$b" -lt "$count" ] || continue
      distance=$((b - p * count / pieces)); distance=${distance#-}
      if [ -z "$best" ] || [ "$distance" -lt "$best_distance" ]; then best=$b best_distance=$distance; fi
    done
    [ -z "$best" ] || starts+=("$best")
  done
  starts+=("$count")
  pieces=$((${#starts[@]} - 1))
fi

# Step 2: one input piece, the matching pieces of @stacks, and one command line per piece.
outputs=()
for ((p = 0; p < pieces; ++p)); do
  range=${times[starts[p]]}:${times[starts[p + 1] - 1]}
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
