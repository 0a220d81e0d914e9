# Failing runs exit with the documented code and leave no output file, whether the output is
# named with -o or is a shell redirection: truncated and corrupted streams, the wrong kind,
# mismatched meshes, NaN coordinates, degenerate and non-manifold input, bad usage.
source "$(dirname "$0")/lib.sh"

# expect_failure CODE PATTERN OUT CMD...: CMD fails with CODE and a message matching PATTERN,
# and leaves neither OUT nor a temporary file of it.
expect_failure() {
  local code=$1 pattern=$2 out=$3
  shift 3
  expect_error "$code" "$pattern" "$@"
  [ "$(wc -l < last.err)" -eq 1 ] || { cat last.err >&2; fail "'$*': more than one error line"; }
  expect_no_file "$out"
}

# expect_failure_both CODE PATTERN CMD...: as expect_failure, once with -o out.fs and once with
# stdout redirected to out.fs.
expect_failure_both() {
  local code=$1 pattern=$2
  shift 2
  expect_failure "$code" "$pattern" out.fs "$@" -o out.fs
  local status=0
  "$@" > out.fs 2> last.err || status=$?
  [ "$status" -eq "$code" ] || { cat last.err >&2; fail "'$* > out.fs' exited $status, expected $code"; }
  grep -Eq -- "$pattern" last.err || { cat last.err >&2; fail "'$* > out.fs': no '$pattern'"; }
  expect_no_file out.fs
}

tetrahedron() {  # tetrahedron FIRST_VERTEX_LINE: a closed tetrahedron as OBJ
  printf '%s\nv 1 -1 -1\nv -1 1 -1\nv -1 -1 1\nf 1 2 3\nf 1 4 2\nf 1 3 4\nf 2 4 3\n' "$1"
}
tetrahedron "v 1 1 1" > a.obj
tetrahedron "v 1.5 1 1" > b.obj
tetrahedron "v nan 1 1" > nan.obj
tetrahedron "v 1 1 1" | sed 's/^f 2 4 3$/f 4 3 2/' > other-faces.obj  # same mesh, listed otherwise
{ tetrahedron "v 1 1 1"; echo "v 9 9 9"; } > five.obj
echo 4 > bad-mask.txt
printf 'v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n' > degenerate.obj
# An edge (1 2) shared by three triangles.
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n' > three-faces.obj
# Two triangles that touch at one vertex only.
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv -1 0 0\nv 0 -1 0\nf 1 2 3\nf 1 4 5\n' > bowtie.obj
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 3 4\n' > flipped-face.obj
printf 'v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n' > quad.obj

# Mesh input to pack.
expect_failure_both 3 "nan.obj: vertex 0 has a coordinate that is not finite" fstack pack nan.obj
expect_failure_both 3 "degenerate.obj: face 0 is degenerate" fstack pack degenerate.obj
expect_failure_both 3 "three-faces.obj: face 2 makes an edge non-manifold" fstack pack three-faces.obj
expect_failure_both 3 "bowtie.obj: vertex 0 is non-manifold" fstack pack bowtie.obj
expect_failure_both 3 "flipped-face.obj: face 1 is oriented inconsistently" fstack pack flipped-face.obj
expect_failure_both 3 "quad.obj: line 5: face with 4 vertices" fstack pack quad.obj
expect_failure_both 3 "other-faces.obj: face 3 is \(3 2 1\) but in a.obj it is \(1 3 2\)" \
  fstack pack a.obj b.obj other-faces.obj
expect_failure_both 3 "five.obj: has 5 vertices but a.obj has 4" fstack pack a.obj five.obj b.obj
expect_failure_both 3 "five.obj: vertex 4 is in no face" fstack pack five.obj
expect_failure_both 3 "nan.obj: vertex 0" fstack pack a.obj nan.obj
expect_failure_both 1 "missing.obj: cannot open" fstack pack a.obj missing.obj
expect_failure_both 2 "--at: 1 times for 2 meshes" fstack pack --at 5 a.obj b.obj
expect_failure_both 2 "--at" fstack pack --at 5,5 a.obj b.obj
expect_failure_both 3 "bad-mask.txt: line 1: vertex 4 is out of range" fstack pack --fixed bad-mask.txt a.obj

fstack pack --at 0,10 a.obj b.obj > good.fs
lta-encode -q good.fs > good.lta
size=$(stat -c %s good.fs)

# Truncated and corrupted streams, to every tool that reads them.
head -c $((size - 30)) good.fs > truncated.fs
head -c 100 good.fs > truncated-header.fs
cp good.fs trailing.fs && printf 'x' >> trailing.fs
cp good.fs flipped.fs
printf '\x55' | dd of=flipped.fs bs=1 seek=$((size - 80)) conv=notrunc status=none
for tool in "lta-encode" "fstack select 0:" "fstack cat" "fstack export --format pc2"; do
  expect_failure_both 3 "truncated.fs: truncated" $tool truncated.fs
  expect_failure_both 3 "truncated-header.fs: truncated" $tool truncated-header.fs
  expect_failure_both 3 "flipped.fs: frame 1: checksum mismatch" $tool flipped.fs
  expect_failure_both 3 "trailing.fs: trailing bytes after the end record" $tool trailing.fs
  expect_failure_both 3 "not a frame stack" $tool a.obj
done
expect_failure 3 "stdin: truncated" out.fs sh -c 'lta-encode -o out.fs - < truncated.fs'
expect_failure 3 "stdin: truncated" out.fs sh -c 'lta-encode < truncated.fs > out.fs'
expect_failure 3 "truncated" out.fs sh -c "head -c $((size - 10)) good.fs | lta-encode -o out.fs"
expect_error 3 "truncated.fs: truncated" fstack info truncated.fs
expect_error 3 "truncated.fs: truncated" fstack diff good.fs truncated.fs
mkdir frames
expect_failure 3 "truncated.fs: truncated" frames/f-0.obj fstack unpack truncated.fs 'frames/f-%d.obj'
[ -z "$(ls -A frames)" ] || fail "unpack of a truncated stack left $(ls -A frames)"
expect_failure 3 "flipped.fs: frame 1: checksum mismatch" frames/f-0.ply \
  fstack unpack flipped.fs 'frames/f-%d.ply'
[ -z "$(ls -A frames)" ] || fail "unpack of a corrupted stack left $(ls -A frames)"

# The wrong kind, and stacks that do not fit together.
expect_failure_both 3 "good.lta: this tool takes a 'positions' stack, not 'lta'" lta-encode good.lta
expect_failure_both 3 "takes a 'positions' stack" fstack export --format mdd good.lta
expect_failure_both 3 "kind 'lta' differs" fstack cat good.fs good.lta
fstack pack --at 20 other-faces.obj > other.fs
expect_failure_both 3 "other.fs: the connectivity differs" fstack cat good.fs other.fs
expect_error 3 "other.fs: face 3 is \(3 2 1\)" fstack diff good.fs other.fs

# A degenerate shell inside a stack (packed from a mesh that is valid at first).
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n' > square.obj
printf 'v 0 0 0\nv 1 0 0\nv 2 0 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n' > squashed.obj
expect_failure_both 3 "squashed.obj: face 0 is degenerate" fstack pack square.obj squashed.obj

# With the output named by -o, a shell's `> file` is a log: a failure keeps it, message and
# all (in every spelling of the option), and removes only the output.
for output in "-o out.fs" "-oout.fs" "--output out.fs" "--output=out.fs"; do
  status=0
  # shellcheck disable=SC2086  # the option and its value are two words in two spellings
  fstack pack nan.obj $output > run.log 2>&1 || status=$?
  [ "$status" -eq 3 ] && grep -q "vertex 0 has a coordinate that is not finite" run.log ||
    { cat run.log >&2 || true; fail "'fstack pack nan.obj $output > run.log 2>&1': exit $status, log lost"; }
  expect_no_file out.fs
done
status=0
lta-encode --no-such-option good.fs -o out.fs > run.log 2>&1 || status=$?
[ "$status" -eq 2 ] && grep -q "usage" run.log || fail "a usage error with -o lost its log"
expect_no_file out.fs

# Usage errors and binary output to a terminal.
expect_failure_both 2 "usage" lta-encode --no-such-option good.fs
expect_failure_both 2 "usage" fstack generate torus
expect_error 2 "only %d, %0Nd and %%" fstack unpack good.fs 'f-%s.obj'
expect_error 2 "unknown mesh format" fstack unpack good.fs 'f-%d.vrml'
if script -qec true /dev/null > /dev/null 2>&1; then  # a pseudo-terminal is available
  status=0
  script -qec "lta-encode" /dev/null > tty.out 2>&1 || status=$?
  [ "$status" -eq 2 ] && grep -q "stdin: no input: stdin is a terminal" tty.out ||
    { cat tty.out >&2; fail "reading a terminal: exit $status"; }
  status=0
  script -qec "fstack generate bar" /dev/null > tty.out 2>&1 || status=$?
  [ "$status" -eq 2 ] && grep -q "refusing to write binary data to a terminal" tty.out ||
    { cat tty.out >&2; fail "binary to a terminal: exit $status"; }
fi
