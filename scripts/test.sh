#!/usr/bin/env bash
# The whole test suite, exactly as CI runs it (.ci/run calls this script).
#
#   scripts/test.sh           everything: fmt, clippy, tests, docs, the static armv7 robot binary
#                             and the robot-side tests under qemu (scripts/build-robot.sh)
#   scripts/test.sh --quick   the inner loop: fmt, clippy, the tests but the slowest (the experiment
#                             end to end, the irace run, the swarm workflow) and the MPI run
#
# It installs what the tests need when missing (Debian packages, below; the rustup armv7
# target, the cross linker and qemu through scripts/build-robot.sh), so a fresh Debian machine
# with Rust passes. Each stage prints its duration.
set -euo pipefail
cd "$(dirname "$0")/.."

quick=0
for arg in "$@"; do
  case "$arg" in
    --quick) quick=1 ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
    *) echo "scripts/test.sh: unknown option $arg" >&2; exit 2 ;;
  esac
done

. scripts/lib.sh
suite_start=$(date +%s)
timings=()
# stage NAME COMMAND...: runs one stage and records its time; a failing stage is named, with the
# times of the stages before it, and ends the suite.
stage() {
  local name=$1; shift
  local start; start=$(date +%s)
  echo "==> $name"
  local status=0
  "$@" || status=$?
  local took=$(( $(date +%s) - start ))
  if [ "$status" != 0 ]; then
    timings+=("$name: FAILED (exit $status) after $took s")
    echo "!!! stage \"$name\" failed (exit $status) after $took s" >&2
    summary >&2
    exit 1
  fi
  timings+=("$name: $took s")
  echo "<== $name: $took s"
}
summary() {
  echo "stages:"
  local t
  for t in "${timings[@]}"; do echo "  $t"; done
  echo "suite time so far: $(( $(date +%s) - suite_start )) s"
}

ARMV7=armv7-unknown-linux-gnueabihf
have_armv7() { rustup target list --installed 2>/dev/null | grep -qx "$ARMV7"; }
ensure_armv7() {
  have_armv7 && return 0
  if command -v rustup >/dev/null && rustup target add "$ARMV7"; then return 0; fi
  echo "!!! WARNING: could not install the Rust standard library for $ARMV7." >&2
  echo "!!! The armv7 robot binary and its tests under qemu are SKIPPED on this machine." >&2
  return 1
}

# Debian packages the tests use, installed when missing: openssh-server (the swarm tests run
# real sshd on loopback), r-cran-irace (the irace round trip), Open MPI and libclang (the MPI
# design; the mpi crate's bindings are generated at build time), chromium (the replay page is
# opened headless).
missing=()
[ -x /usr/sbin/sshd ] || missing+=(openssh-server)
Rscript -e 'quit(status = !requireNamespace("irace", quietly = TRUE))' >/dev/null 2>&1 || missing+=(r-cran-irace)
command -v mpirun >/dev/null || missing+=(openmpi-bin libopenmpi-dev)
# The library bindgen (clang-sys) loads is libclang.so or libclang-N.so, not libclang-cpp.so.
have_libclang() {
  local f
  for f in /usr/lib/llvm-*/lib/libclang.so* /usr/lib/llvm-*/lib/libclang-[0-9]*.so* \
           /usr/lib/*-linux-gnu/libclang.so* /usr/lib/*-linux-gnu/libclang-[0-9]*.so*; do
    [ -e "$f" ] && return 0
  done
  [ -n "${LIBCLANG_PATH:-}" ] && [ -d "$LIBCLANG_PATH" ]
}
have_libclang || missing+=(libclang-dev clang)
command -v pkg-config >/dev/null || missing+=(pkg-config)
command -v chromium >/dev/null || missing+=(chromium)
if [ ${#missing[@]} -gt 0 ]; then
  echo "==> installing ${missing[*]} (needed by the tests)"
  apt_install "scripts/test.sh (the tests)" "${missing[@]}"
fi

export CARGO_TERM_COLOR=${CARGO_TERM_COLOR:-never}
# The property tests draw their cases from this seed here, so that a run of the suite can be
# repeated exactly; `cargo test` alone draws new cases each time (how they found the defects
# they did). A case that fails is printed with the values that make it fail.
export PROPTEST_RNG_SEED=${PROPTEST_RNG_SEED:-2020}

stage "format" cargo fmt --all -- --check
stage "clippy" cargo clippy --workspace --all-targets --quiet -- -D warnings
if [ "$quick" = 0 ]; then
  stage "tests" cargo test --workspace --quiet
  stage "MPI: 3 ranks on loopback" cargo test -p designer --features mpi --test mpi --quiet
  stage "docs" env RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet
  if ensure_armv7; then
    stage "armv7 robot binary, tests under qemu" scripts/build-robot.sh
  fi
else
  stage "tests (quick)" cargo test --workspace --quiet -- \
    --skip a_killed_experiment_resumes --skip irace_tunes_through --skip flash_start_status
fi
summary
echo "all stages passed in $(( $(date +%s) - suite_start )) s"
