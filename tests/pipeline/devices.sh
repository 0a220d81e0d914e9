# Device choice: --device, the SHELLSPLINE_DEVICE environment variable (which --device
# overrides), --list-devices, the exit codes of bad choices, and CPU and OpenCL results agreeing.
source "$(dirname "$0")/lib.sh"

fstack generate hexagon > hexagon.fs
lta-encode --list-devices > devices.txt
grep -q "^cpu" devices.txt || fail "--list-devices lists no CPU path"

SHELLSPLINE_DEVICE=cpu lta-encode hexagon.fs > cpu.lta 2> cpu.err
grep -q "on CPU" cpu.err || { cat cpu.err >&2; fail "SHELLSPLINE_DEVICE=cpu did not choose the CPU path"; }
lta-encode --device cpu hexagon.fs 2>&1 > /dev/null | grep -q "on CPU" || fail "--device cpu"
expect_error 2 "SHELLSPLINE_DEVICE: 'gpu' is not one of auto, cpu, opencl, opencl:N" \
  env SHELLSPLINE_DEVICE=gpu lta-encode hexagon.fs -o never.lta
expect_no_file never.lta
expect_error 2 "'fast' is not one of" lta-encode --device fast hexagon.fs -o never.lta
expect_error 5 "there is no OpenCL device 99" lta-encode --device opencl:99 hexagon.fs -o never.lta
expect_no_file never.lta

# auto: a non-CPU OpenCL device with double precision if there is one, else the CPU path.
auto_expected="on CPU"
grep "^opencl:" devices.txt | grep "non-CPU device" | grep -qv "unusable" && auto_expected="on OpenCL"
lta-encode hexagon.fs 2>&1 > /dev/null | grep -q "$auto_expected" || fail "auto did not run $auto_expected"

if grep -q "^opencl:" devices.txt && ! grep "^opencl:" devices.txt | grep -q "unusable"; then
  SHELLSPLINE_DEVICE=opencl lta-encode hexagon.fs > opencl.lta 2> opencl.err
  grep -q "on OpenCL" opencl.err || fail "SHELLSPLINE_DEVICE=opencl did not choose OpenCL"
  # --device overrides the environment.
  SHELLSPLINE_DEVICE=opencl lta-encode --device cpu hexagon.fs 2>&1 > /dev/null | grep -q "on CPU" ||
    fail "--device does not override SHELLSPLINE_DEVICE"
  expect_exit 0 fstack diff --tol 1e-12 cpu.lta opencl.lta
else
  echo "no usable OpenCL device: only the CPU path was tested" >&2
  expect_error 5 "no OpenCL device" lta-encode --device opencl hexagon.fs -o never.lta
fi
