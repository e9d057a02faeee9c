#!/usr/bin/env bash
# Builds the robot binary for the e-puck's Gumstix Overo (ARMv7 Cortex-A8, Linux) and checks it
# under emulation.
#
#   scripts/build-robot.sh            build target/robot/epuck-runtime (static, stripped), run it
#                                     ($CARGO_TARGET_DIR/robot/ when CARGO_TARGET_DIR is set)
#                                     and the robot-side tests under qemu-arm-static -cpu cortex-a8
#   scripts/build-robot.sh --no-tests build and run the binary only
#
# The binary is statically linked (glibc, +crt-static), so it does not depend on the robot's C
# library or float ABI; it needs a Linux kernel no older than the one it prints. See
# docs/robot.md for deploying it. Installs what it needs when missing (the rustup target; on
# Debian, as root: gcc-arm-linux-gnueabihf, libc6-dev-armhf-cross, qemu-user-static).
set -euo pipefail
cd "$(dirname "$0")/.."

tests=1
for arg in "$@"; do
  case "$arg" in
    --no-tests) tests=0 ;;
    -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
    *) echo "scripts/build-robot.sh: unknown option $arg" >&2; exit 2 ;;
  esac
done

. scripts/lib.sh
TARGET=armv7-unknown-linux-gnueabihf
PACKAGES=(gcc-arm-linux-gnueabihf libc6-dev-armhf-cross binutils-arm-linux-gnueabihf qemu-user-static)

if ! rustup target list --installed 2>/dev/null | grep -qx "$TARGET"; then
  echo "==> installing the Rust standard library for $TARGET"
  rustup target add "$TARGET"
fi
if ! command -v arm-linux-gnueabihf-gcc >/dev/null || ! command -v qemu-arm-static >/dev/null; then
  echo "==> installing the cross linker and qemu (${PACKAGES[*]})"
  apt_install scripts/build-robot.sh "${PACKAGES[@]}"
fi

# Everything for the target goes through these, so that no cargo configuration file is needed
# and the host build keeps its own flags.
export CARGO_TARGET_ARMV7_UNKNOWN_LINUX_GNUEABIHF_LINKER=arm-linux-gnueabihf-gcc
export CARGO_TARGET_ARMV7_UNKNOWN_LINUX_GNUEABIHF_RUSTFLAGS="-C target-feature=+crt-static"
export CARGO_TARGET_ARMV7_UNKNOWN_LINUX_GNUEABIHF_RUNNER="qemu-arm-static -cpu cortex-a8"
QEMU=(qemu-arm-static -cpu cortex-a8)

echo "==> building epuck-runtime for $TARGET (static)"
start=$(date +%s)
cargo build --release --quiet -p runtime --bin epuck-runtime --target "$TARGET"
# Cargo's output folder: CARGO_TARGET_DIR when set, as cargo itself does.
target_dir=${CARGO_TARGET_DIR:-target}
built=$target_dir/$TARGET/release/epuck-runtime
if [ ! -f "$built" ]; then
  echo "scripts/build-robot.sh: cargo built no $built (is the target folder elsewhere, e.g. in a cargo config's build.target-dir?)" >&2
  exit 1
fi
mkdir -p "$target_dir/robot"
robot=$target_dir/robot/epuck-runtime
arm-linux-gnueabihf-strip -o "$robot" "$built"
echo "    built in $(( $(date +%s) - start )) s"

echo "==> what was built"
file "$robot" | sed 's/^/    /'
if ! file "$robot" | grep -q "statically linked"; then
  echo "scripts/build-robot.sh: $robot is not statically linked" >&2
  exit 1
fi
kernel=$(file "$robot" | grep -o 'for GNU/Linux [0-9.]*' | awk '{print $3}')
printf '    size: %s bytes stripped (%s KiB); %s bytes with symbols\n' \
  "$(stat -c %s "$robot")" "$(( $(stat -c %s "$robot") / 1024 ))" "$(stat -c %s "$built")"
echo "    oldest kernel it runs on: Linux ${kernel:-unknown} (the ELF ABI note; check \`uname -r\` on the robot)"

echo "==> running it under ${QEMU[*]}"
"${QEMU[@]}" "$robot" --version | sed 's/^/    /'
fixture=tests/fixtures/golden/gianduja-v1.gfsm
"${QEMU[@]}" "$robot" verify "$fixture" | sed 's/^/    /'
"${QEMU[@]}" "$robot" run "$fixture" --backend null --duration 1 --id 3 | sed 's/^/    /'

if [ "$tests" = 1 ]; then
  echo "==> the robot-side tests on $TARGET, under qemu"
  start=$(date +%s)
  # The protocol drivers and calibration (hal), the executor and its loop (runtime), and the
  # real back end against the board emulators (gianduja-tests). The process tests of
  # runtime/tests/robot_binary.rs spawn the binary directly and stay on the host.
  cargo test --release --quiet --target "$TARGET" -p hal --features epuck --lib
  cargo test --release --quiet --target "$TARGET" -p runtime --lib \
    --test executor --test modules --test reference_model --test run_loop
  cargo test --release --quiet --target "$TARGET" -p gianduja-tests --test real_backend
  echo "    passed in $(( $(date +%s) - start )) s"
fi
echo "robot binary: $robot"
