#!/usr/bin/env bash
# Our iterated F-race against the real irace (R, through `gianduja irace export`) at the same
# budget: Gianduja on STOP.
#
#   scripts/irace-vs-race.sh [BUDGET] [RUNS]      (defaults: 20000 5)
#
# Each search designs RUNS controllers (seeds 1..RUNS), both with 2 parallel simulations. Every
# controller is then scored on the same 50 fresh seeds. Printed: each design's wall time and
# median, then per search the median of all its scores and the mean wall time. Results are kept
# in target/irace-vs-race (rerunning skips finished designs).
set -euo pipefail
cd "$(dirname "$0")/.."
budget=${1:-20000}
runs=${2:-5}
out=${OUT:-target/irace-vs-race}
irace=$(Rscript -e "cat(system.file('bin', 'irace', package = 'irace'))")
[ -x "$irace" ] || { echo "needs R's irace package (Debian: r-cran-irace)" >&2; exit 1; }
cargo build -q --release -p designer --bin gianduja
g=$(pwd)/target/release/gianduja
mkdir -p "$out"

for seed in $(seq 1 "$runs"); do
  ours="$out/ours-$budget-$seed.gfsm"
  if [ ! -f "$ours" ]; then
    rm -f "$ours.checkpoint"
    start=$(date +%s.%N)
    "$g" design --mission stop --method gianduja --budget "$budget" --seed "$seed" --threads 2 \
      -o "$ours" > "$ours.txt" 2> "$ours.err"
    awk -v a="$start" -v b="$(date +%s.%N)" "BEGIN {print b - a}" > "$ours.seconds"
  fi
  theirs="$out/irace-$budget-$seed.gfsm"
  if [ ! -f "$theirs" ]; then
    dir="$out/irace-$budget-$seed"
    rm -rf "$dir"
    "$g" irace export --method gianduja --mission stop --budget "$budget" --seed "$seed" --parallel 2 "$dir" > /dev/null
    start=$(date +%s.%N)
    (cd "$dir" && "$irace" --scenario scenario.txt > irace.log 2>&1)
    awk -v a="$start" -v b="$(date +%s.%N)" "BEGIN {print b - a}" > "$theirs.seconds"
    best=$(sed -n '/^# Best configurations as commandlines/{n;p;q}' "$dir/irace.log")
    "$g" controller import --method gianduja --irace-line "$best" -o "$theirs" 2> /dev/null
  fi
done

scores() { "$g" evaluate "$1" --mission stop --runs 50 --seed 424242 --format csv | tail -n +2 | cut -d, -f3; }
median() { sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
printf '%-8s %5s %10s %10s\n' search seed seconds median
for search in ours irace; do
  : > "$out/$search-all.txt"
  total=0
  for seed in $(seq 1 "$runs"); do
    file="$out/$search-$budget-$seed.gfsm"
    scores "$file" > "$out/$search-$seed.scores"
    cat "$out/$search-$seed.scores" >> "$out/$search-all.txt"
    seconds=$(cat "$file.seconds")
    total=$(awk -v a="$total" -v b="$seconds" "BEGIN {print a + b}")
    printf '%-8s %5s %10.0f %10s\n' "$search" "$seed" "$seconds" "$(median < "$out/$search-$seed.scores")"
  done
  printf '%-8s %5s %10.0f %10s   (all %s scores; mean wall time)\n' "$search" all "$(awk -v a="$total" -v n="$runs" "BEGIN {print a / n}")" \
    "$(median < "$out/$search-all.txt")" "$(wc -l < "$out/$search-all.txt")"
done
