#!/usr/bin/env bash
# stage-times.sh LOG [TITLE]: prints the stages of a stage-time log (timed.sh; the last entry of
# a stage counts), in pipeline order, and their sums in the columns of the paper's Table 2: decimation, coarse
# optimisation and reconstruction (coarse-*), prolongation, fine optimisation and
# reconstruction (fine-*).
set -euo pipefail
log=$1 title=${2:-$(basename "$(dirname "$1")")}
LC_ALL=C awk -v title="$title" '
  function rank(s) { return s == "decimation" ? 0 : s ~ /^coarse-/ ? 1 : s == "prolongation" ? 2 : 3 }
  { seconds[$1] = $2; peak[$1] = $3; if (!($1 in seen)) { seen[$1] = 1; order[++n] = $1 } }
  END {
    for (i = 2; i <= n; ++i)  # stable insertion sort by pipeline rank
      for (j = i; j > 1 && rank(order[j - 1]) > rank(order[j]); --j) { t = order[j]; order[j] = order[j - 1]; order[j - 1] = t }
    printf "%s: stage times (s) and peak memory\n", title
    for (i = 1; i <= n; ++i) {
      s = order[i]
      printf "  %-20s %9.2f s %9.0f MiB\n", s, seconds[s], peak[s] / 1024
      group = s ~ /^coarse-/ ? "coarse" : s ~ /^fine-/ ? "fine" : s
      sum[group] += seconds[s]; total += seconds[s]
      if (peak[s] > top) top = peak[s]
    }
    printf "  Table 2: decim. %.2f | coarse opt./recon. %.2f | prol. %.2f | fine opt./recon. %.2f | total %.2f s, peak %.0f MiB\n",
           sum["decimation"], sum["coarse"], sum["prolongation"], sum["fine"], total, top / 1024
  }' "$log"
