# Shared helpers for the pipeline tests; each test script sources this file.
# Environment (set by ctest): SHELLSPLINE_BIN (the tools), SHELLSPLINE_SHARED_DATA, POCL_CACHE_DIR.
set -euo pipefail

: "${SHELLSPLINE_BIN:?run through ctest, or set SHELLSPLINE_BIN to build/bin}"
export PATH="$SHELLSPLINE_BIN:$PATH"
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"

fail() {
  echo "FAIL: $*" >&2
  exit 1
}

# expect_exit CODE CMD...: runs CMD (stderr kept in last.err) and checks its exit code.
expect_exit() {
  local expected=$1
  shift
  local status=0
  "$@" 2>last.err || status=$?
  if [ "$status" -ne "$expected" ]; then
    cat last.err >&2
    fail "'$*' exited $status, expected $expected"
  fi
}

# expect_error CODE PATTERN CMD...: exit code CODE, one error line on stderr matching PATTERN.
expect_error() {
  local expected=$1 pattern=$2
  shift 2
  expect_exit "$expected" "$@"
  grep -Eq -- "$pattern" last.err || { cat last.err >&2; fail "'$*': stderr does not match '$pattern'"; }
}

# expect_no_file PATH: a failed run left nothing behind.
expect_no_file() {
  [ ! -e "$1" ] || fail "$1 exists after a failed run"
  ! ls -a "$(dirname "$1")" | grep -q "^\.$(basename "$1")\.tmp\." || fail "temporary file of $1 left behind"
}

# have_shared_data DIR: true when ../shared/data/DIR is present (tests using it skip otherwise).
have_shared_data() {
  [ -d "${SHELLSPLINE_SHARED_DATA:-/nonexistent}/$1" ]
}

# decimated_bar_with_blend: coarse.fs, the bar decimated to 120 vertices (hierarchy h.txt), and
# blended.fs, its keyframes blended linearly at every time 0..20 (no keyframes flagged).
decimated_bar_with_blend() {
  fstack generate bar > bar.fs
  shell-decimate --vertices 120 --hierarchy h.txt bar.fs > coarse.fs
  fstack unpack coarse.fs 'c-%02d.obj'
  local meshes=() t a
  for t in $(seq 0 20); do
    a=$(( t < 10 ? 0 : 10 ))
    awk -v s="$(awk -v t="$t" -v a="$a" 'BEGIN { print (t - a) / 10 }')" '
      FNR == NR { if ($1 == "v") { x[++n] = $2; y[n] = $3; z[n] = $4 }; next }
      $1 == "v" { ++m; printf "v %.17g %.17g %.17g\n", (1 - s) * x[m] + s * $2, (1 - s) * y[m] + s * $3, (1 - s) * z[m] + s * $4; next }
      { print }' "c-$(printf %02d "$a").obj" "c-$(printf %02d $((a + 10))).obj" > "p-$t.obj"
    meshes+=("p-$t.obj")
  done
  fstack pack --not-key --at "$(seq -s, 0 20)" "${meshes[@]}" > blended.fs
}
