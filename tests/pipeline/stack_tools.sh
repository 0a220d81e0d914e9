# fstack and lta-encode end to end: pack, encode, info (text and JSON), export (PC2 and MDD,
# byte by byte), diff (exit 0 and 1, --rigid), select and cat (joined = original).
source "$(dirname "$0")/lib.sh"

# checksums FILE: the frame checksums `fstack info --json` reports, one per line.
checksums() {
  fstack info --json "$1" | grep -o '"checksum": "[0-9a-f]*"'
}

# A tetrahedron in two poses, as OBJ files.
cat > tet-a.obj <<'EOF'
v 1 1 1
v 1 -1 -1
v -1 1 -1
v -1 -1 1
f 1 2 3
f 1 4 2
f 1 3 4
f 2 4 3
EOF
sed 's/^v 1 1 1$/v 1.5 1 1/' tet-a.obj > tet-b.obj
printf '# fixed\n0 2\n' > mask.txt

# pack: times, fixed vertices, keyframe flags; info in both forms.
fstack pack --at 0,10 --fixed mask.txt tet-a.obj tet-b.obj > tet.fs
fstack info tet.fs > info.txt
grep -q "4 vertices, 4 faces, 6 edges (0 on the boundary)" info.txt || fail "info: mesh line"
grep -q "fixed vertices: 2" info.txt || fail "info: fixed vertices"
grep -q "frames: 2 (2 keyframes), all checksums verified" info.txt || fail "info: frames"
grep -q "1. fstack 0.1.0 pack --at 0,10 --fixed mask.txt tet-a.obj tet-b.obj" info.txt ||
  fail "info: provenance"
fstack info --json tet.fs > info.json
grep -q '"kind": "positions"' info.json || fail "info --json: kind"
grep -q '{"index": 1, "time": 10, "key": true, "blocks": "POSI"' info.json || fail "info --json: frame"
if command -v python3 > /dev/null; then
  python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert d["fixed"] == 2 and len(d["frames"]) == 2' info.json ||
    fail "info --json is not the expected JSON"
fi
fstack pack -q --not-key tet-a.obj > loose.fs
fstack info loose.fs | grep -q "(0 keyframes)" || fail "pack --not-key"

# unpack and pack again: exact (OBJ keeps every digit), times from the file names.
fstack unpack -q tet.fs 'meshes/t-%03d.obj'  # creates the folder
[ -f meshes/t-000.obj ] && [ -f meshes/t-010.obj ] || fail "unpack names by frame time"
fstack pack --at 0,10 --fixed mask.txt meshes/t-000.obj meshes/t-010.obj > again.fs
expect_exit 0 fstack diff tet.fs again.fs

# lta-encode: the kind changes, keyframes keep positions, the provenance grows.
lta-encode -q tet.fs > tet.lta
fstack info tet.lta | grep -q "kind lta" || fail "lta-encode: kind"
fstack info --json tet.lta | grep -q '"blocks": "POSI,LENG,ANGL,AREA"' || fail "lta-encode: blocks"
fstack info tet.lta | grep -q "2. lta-encode 0.1.0 -q tet.fs" || fail "lta-encode: provenance"
expect_exit 0 fstack diff tet.lta tet.lta
fstack generate bar | fstack select --keys : | lta-encode -q > bar.lta
fstack info bar.lta | grep -q "3 keyframes" || fail "stdin to stdout pipeline"

# diff: exit 0 within the tolerance, 1 beyond, --rigid aligns a rotated copy.
fstack generate bar > bar.fs
fstack unpack -q bar.fs 'bar-%02d.obj'
awk '/^v /{printf "v %.17g %.17g %.17g\n", -$3 + 1, $2 - 2, $4 + 0.5; next} {print}' bar-10.obj > rotated.obj
fstack pack --at 10 bar-10.obj > straight.fs
fstack pack --at 10 rotated.obj > rotated.fs
expect_exit 1 fstack diff straight.fs rotated.fs
expect_exit 0 fstack diff --rigid --tol 1e-12 straight.fs rotated.fs
fstack diff --rigid --tol 1e-12 straight.fs rotated.fs > diff.txt
grep -q "after rigid alignment: within tolerance 1e-12" diff.txt || fail "diff summary"
expect_exit 1 fstack diff --rigid --tol 0 tet.fs <(fstack pack -q --at 0,10 tet-a.obj tet-a.obj)
expect_exit 0 fstack diff --tol 0.5 tet.fs <(fstack pack -q --at 0,10 tet-a.obj tet-a.obj)
expect_exit 1 fstack diff --tol 0.49 tet.fs <(fstack pack -q --at 0,10 tet-a.obj tet-a.obj)
expect_exit 1 fstack diff bar.fs straight.fs                  # frame counts differ
expect_error 3 "kind 'lta' differs" fstack diff tet.fs tet.lta
expect_error 2 "usage" fstack diff tet.fs
expect_error 2 "usage" fstack diff --tol -1 tet.fs tet.fs

# select and cat: pieces joined give back the very same frames.
fstack select 0:0 bar.fs > first.fs
fstack select 1: bar.fs > rest.fs
fstack select --times 10,20 bar.fs > by-time.fs
[ "$(checksums by-time.fs | wc -l)" -eq 2 ] || fail "select --times"
fstack cat first.fs rest.fs > joined.fs
[ "$(checksums joined.fs)" = "$(checksums bar.fs)" ] || fail "cat of the selected parts differs"
expect_exit 0 fstack diff joined.fs bar.fs
expect_error 3 "first frame time 0 is not after" fstack cat bar.fs bar.fs
expect_error 2 "not a range" fstack select 3-7 bar.fs

# export: PC2 (little-endian) and MDD (big-endian), headers byte for byte, sizes exact.
fstack export --format pc2 bar.fs > bar.pc2
# "POINTCACHE2\0", version 1, 656 points, start frame 0.0, sample rate 10.0, 3 samples.
printf 'POINTCACHE2\0\1\0\0\0\x90\2\0\0\0\0\0\0\0\0\x20\x41\3\0\0\0' > pc2-header
cmp -n 32 bar.pc2 pc2-header || fail "PC2 header: $(od -An -tx1 -N32 bar.pc2)"
[ "$(stat -c %s bar.pc2)" -eq $((32 + 3 * 656 * 12)) ] || fail "PC2 size"
fstack export --format mdd --fps 10 -o bar.mdd bar.fs
# 3 frames, 656 points, times 0.0 1.0 2.0 s, big-endian.
printf '\0\0\0\3\0\0\2\x90\0\0\0\0\x3f\x80\0\0\x40\0\0\0' > mdd-header
cmp -n 20 bar.mdd mdd-header || fail "MDD header: $(od -An -tx1 -N20 bar.mdd)"
[ "$(stat -c %s bar.mdd)" -eq $((8 + 3 * 4 + 3 * 656 * 12)) ] || fail "MDD size"
if command -v python3 > /dev/null; then
  python3 - bar.pc2 bar.mdd bar-00.obj bar-20.obj <<'EOF' || fail "point cache coordinates"
import struct, sys
pc2, mdd = open(sys.argv[1], 'rb').read(), open(sys.argv[2], 'rb').read()
def vertices(path):
    return [[float(w) for w in line.split()[1:4]] for line in open(path) if line.startswith('v ')]
for sample, obj in ((0, sys.argv[3]), (2, sys.argv[4])):
    expected = [struct.unpack('<f', struct.pack('<f', c))[0] for v in vertices(obj) for c in v]
    got_pc2 = struct.unpack_from('<%df' % len(expected), pc2, 32 + sample * len(expected) * 4)
    got_mdd = struct.unpack_from('>%df' % len(expected), mdd, 20 + sample * len(expected) * 4)
    assert list(got_pc2) == expected and list(got_mdd) == expected, sample
EOF
fi
expect_error 3 "equal spacing PC2 needs" fstack export --format pc2 <(fstack pack -q --at 0,1,3 tet-a.obj tet-b.obj tet-a.obj)
expect_error 3 "takes a 'positions' stack" fstack export --format mdd tet.lta -o never.mdd
expect_no_file never.mdd
expect_error 2 "usage" fstack export --format obj bar.fs

# Devices and FIFOs (-o /dev/null) are written in place, never replaced by a renamed
# temporary file. Tested on FIFOs: a regression must not replace /dev/null of the machine.
fstack generate bar > bar-again.fs
mkfifo out.fifo
cat out.fifo > from-fifo.lta &
lta-encode -q -o out.fifo bar-again.fs
wait
[ -p out.fifo ] || fail "lta-encode -o FIFO replaced the FIFO"
expect_exit 0 fstack diff --tol 0 from-fifo.lta <(lta-encode -q bar-again.fs)
mkfifo mesh-00.obj
expect_error 1 "is a device, FIFO or socket" fstack unpack bar-again.fs 'mesh-%02d.obj'
[ -p mesh-00.obj ] || fail "fstack unpack replaced a FIFO"
