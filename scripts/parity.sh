#!/usr/bin/env bash
# Regenerates docs/fidelity.md: every controller of plans/parity/*.txt and the first two of each
# group of the paper's designs, 100 runs each in our simulator and in the user's ARGoS3 +
# AutoMoDe-Gianduja (about 70 minutes on 2 cores, nearly all of it in ARGoS3).
#
#   scripts/parity.sh [--argos-config FILE] [--runs N]
#
# Needs a built reference stack (see docs/fidelity.md, "Setting up ARGoS3") and its
# configuration: --argos-config FILE, or $GIANDUJA_ARGOS, or ~/.config/gianduja/argos.toml.
set -euo pipefail
cd "$(dirname "$0")/.."
config=() runs=100
while [ $# -gt 0 ]; do
  case "$1" in
    --argos-config) config=(--argos-config "$2"); shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) echo "scripts/parity.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
cargo build --release --quiet -p designer --bin gianduja
exec target/release/gianduja parity plans/parity/*.txt --paper 2 --runs "$runs" "${config[@]}" --markdown docs/fidelity.md
