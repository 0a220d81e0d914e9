# shell-decimate and prolongate as tools: counts, the hierarchy in the header and in a file,
# keyframes back bit for bit, determinism at 1 and 2 threads, and the failure modes.
examples="$(cd "$(dirname "$0")/../../examples" && pwd)"
source "$(dirname "$0")/lib.sh"

fstack generate bar > bar.fs
shell-decimate --vertices 120 --hierarchy h.txt bar.fs > coarse.fs
fstack info coarse.fs | grep -q "120 vertices" || fail "coarse stack has not 120 vertices"
fstack info --json coarse.fs | grep -q '"hierarchy fine-vertices 656 ' || fail "no hierarchy line in the header"
line=$(grep '^hierarchy ' h.txt)
fstack info --json coarse.fs | grep -qF "\"$line\"" || fail "the hierarchy file and header line differ"
shell-decimate --fraction 0.5 bar.fs | fstack info - | grep -q "328 vertices" || fail "--fraction 0.5 of 656"

# Keyframes come back bit for bit, the used hierarchy line is dropped, the fine mesh is back.
prolongate --fine bar.fs coarse.fs > fine.fs
"$examples/same-frames.sh" bar.fs fine.fs
fstack info --json fine.fs | grep -q '"metadata": \[\]' || fail "prolongate kept the hierarchy line"
fstack info fine.fs | grep -q "656 vertices" || fail "prolongate did not write the fine mesh"

# Deterministic, and the same at 1 and 2 threads (whole files: same arguments, same provenance).
OMP_NUM_THREADS=1 shell-decimate --vertices 120 bar.fs > one.fs
OMP_NUM_THREADS=2 shell-decimate --vertices 120 bar.fs > two.fs
cmp -s one.fs two.fs || fail "shell-decimate differs between 1 and 2 threads"
OMP_NUM_THREADS=1 prolongate --fine bar.fs coarse.fs > one-fine.fs
OMP_NUM_THREADS=2 prolongate --fine bar.fs coarse.fs > two-fine.fs
cmp -s one-fine.fs two-fine.fs || fail "prolongate differs between 1 and 2 threads"
SHELLSPLINE_DEVICE=cpu shell-decimate --vertices 120 bar.fs > cpu.fs
"$examples/same-frames.sh" cpu.fs one.fs

# A coarse stack that lost its header line needs the hierarchy file.
fstack unpack coarse.fs 'c-%02d.obj'
fstack pack --at 0,10,20 c-00.obj c-10.obj c-20.obj > repacked.fs
expect_error 3 "no 'hierarchy' line" prolongate --fine bar.fs repacked.fs -o out.fs
expect_no_file out.fs
prolongate --fine bar.fs --hierarchy h.txt repacked.fs > from-file.fs
fstack info from-file.fs | grep -q "656 vertices" || fail "prolongate --hierarchy"

# Mismatched meshes and hierarchies.
fstack generate ellipsoids > ellipsoids.fs
expect_error 3 "another fine mesh" prolongate --fine ellipsoids.fs coarse.fs -o out.fs
expect_no_file out.fs
shell-decimate --vertices 100 bar.fs > other.fs
expect_error 3 "another coarse mesh" prolongate --fine bar.fs --hierarchy h.txt other.fs -o out.fs
echo "hierarchy fine-vertices 656" > broken.txt
expect_error 3 "hierarchy line" prolongate --fine bar.fs --hierarchy broken.txt coarse.fs -o out.fs

# Usage and input errors.
expect_error 2 "--vertices N or --fraction G" shell-decimate bar.fs -o out.fs
expect_error 2 "excludes" shell-decimate --vertices 10 --fraction 0.5 bar.fs -o out.fs
expect_error 2 "--fraction" shell-decimate --fraction 0 bar.fs -o out.fs
expect_error 2 "fine" prolongate coarse.fs -o out.fs
expect_no_file out.fs
lta-encode bar.fs > bar.lta
expect_error 3 "not .lta." shell-decimate --vertices 10 bar.lta -o out.fs
expect_error 3 "not .lta." prolongate --fine bar.fs bar.lta -o out.fs
expect_no_file out.fs

# A target that the fixed vertices make unreachable: the best result, exit 4.
expect_error 4 "stopped at" shell-decimate --keep-fixed --vertices 10 bar.fs -o kept.fs
fstack info kept.fs | grep -q "fixed vertices: 16" || fail "--keep-fixed lost fixed vertices"
