# The basic pipeline: generate, encode, inspect, unpack, and the first failure modes.
source "$(dirname "$0")/lib.sh"

fstack generate bar > bar.fs
fstack info bar.fs | grep -q "656 vertices"
lta-encode bar.fs > bar.lta
fstack info --json bar.lta | grep -q '"kind": "lta"'
fstack unpack bar.fs "frame-%02d.obj"
[ -s frame-00.obj ] && [ -s frame-10.obj ] && [ -s frame-20.obj ] || fail "unpack wrote no meshes"
fstack pack --at 0,10,20 frame-00.obj frame-10.obj frame-20.obj > repacked.fs
fstack info repacked.fs | grep -q "3 keyframes"

# A truncated stream is an error, and a failed run leaves no output file.
head -c 5000 bar.fs > truncated.fs
expect_error 3 "truncated" lta-encode truncated.fs -o out.lta
expect_no_file out.lta
expect_error 3 "truncated" lta-encode truncated.fs > out2.lta
expect_no_file out2.lta
