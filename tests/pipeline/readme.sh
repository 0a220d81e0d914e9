# The five-line pipeline of README.md, run as written.
source "$(dirname "$0")/lib.sh"

readme=$(dirname "$0")/../../README.md
sed -n '/^## A pipeline/,/^With your own meshes/p' "$readme" | grep '^    ' | sed 's/^    //' > pipeline.sh
[ "$(wc -l < pipeline.sh)" -eq 5 ] || fail "README's pipeline is not five lines"
bash -euo pipefail pipeline.sh > info.txt
grep -q "3 keyframes" info.txt || fail "fstack info printed no summary"
for file in keys.fs spline.fs fast.fs bar-00.obj bar-10.obj bar-20.obj; do
  [ -s "$file" ] || fail "the README pipeline wrote no $file"
done
