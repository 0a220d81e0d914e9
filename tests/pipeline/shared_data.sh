# Real keyframes from ../shared/data (skipped when absent): the cactus poses with the bottom
# mask through pack, unpack (PLY, exact) and lta-encode.
source "$(dirname "$0")/lib.sh"

if ! have_shared_data cactus; then
  echo "shared data absent: skipped" >&2
  exit 0
fi
data=$SHELLSPLINE_SHARED_DATA/cactus
fstack pack --at 0,10,20 --fixed "$data/cactusBottomMask_indices.txt" \
  "$data/cactus5.ply" "$data/cactus0.ply" "$data/cactus13.ply" > cactus.fs
fstack info cactus.fs | grep -q "5261 vertices, 10518 faces" || fail "cactus mesh"
fstack info cactus.fs | grep -q "fixed vertices: 311" || fail "cactus mask"
mkdir out
fstack unpack -q cactus.fs 'out/cactus-%02d.ply'
fstack pack --at 0,10,20 --fixed "$data/cactusBottomMask_indices.txt" out/cactus-{00,10,20}.ply > again.fs
expect_exit 0 fstack diff cactus.fs again.fs
lta-encode -q cactus.fs | fstack info - | grep -q "kind lta" || fail "lta-encode of the cactus"
