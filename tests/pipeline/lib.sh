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
