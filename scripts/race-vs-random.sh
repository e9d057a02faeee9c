#!/usr/bin/env bash
# Iterated F-race against uniform random search at the same budget, on the three cases of
# issue 4: stop and decision with gianduja, beacon-stop with gianduja2-e.
#
#   scripts/race-vs-random.sh [BUDGET] [SEED]      (defaults: 20000 1)
#
# For each case: one design by each search with the same budget and seed; random search draws
# budget/10 uniform controllers, scores each on the same 10 seeds and keeps the best mean. Both
# results are then scored on the same 50 fresh seeds; the medians are printed.
set -euo pipefail
cd "$(dirname "$0")/.."
budget=${1:-20000}
seed=${2:-1}
out=${OUT:-target/race-vs-random}
cargo build -q --release -p designer --bin gianduja
g=target/release/gianduja
mkdir -p "$out"
printf '%-14s %-12s %14s %14s\n' mission method race random
for case in stop:gianduja decision:gianduja beacon-stop:gianduja2-e; do
  mission=${case%%:*}
  method=${case##*:}
  for search in method random; do
    file="$out/$mission-$method-$search-$budget-$seed.gfsm"
    if [ ! -f "$file" ]; then
      rm -f "$file.checkpoint"
      "$g" design --mission "$mission" --method "$method" --budget "$budget" --seed "$seed" \
        --optimizer "$search" -o "$file" > "$file.txt" 2> "$file.err"
    fi
  done
  median() {
    "$g" evaluate "$1" --mission "$mission" --runs 50 --seed 424242 | awk '/^median/ {print $2}'
  }
  race=$(median "$out/$mission-$method-method-$budget-$seed.gfsm")
  random=$(median "$out/$mission-$method-random-$budget-$seed.gfsm")
  printf '%-14s %-12s %14s %14s\n' "$mission" "$method" "$race" "$random"
done
