#!/bin/bash
# Which difference between the design model and the pseudo-reality costs designs most?
#
# Scores the designs of one mission of an experiment directory, and the paper's own designs of
# the same methods, in the design model, in the design model with one of the pseudo-reality's
# differences added (wheel noise, packet loss, light noise, the per-run warps), and in the
# pseudo-reality. Each design's score is the mean of RUNS runs (the same seeds for every design),
# and each line gives the median and the mean of those scores over a group's designs.
#
#   scripts/pseudo-reality-ablation.sh EXPERIMENT_DIR MISSION [RUNS]
#
# GIANDUJA names the binary (default: target/release/gianduja of this checkout).
set -euo pipefail

here=$(cd "$(dirname "$0")/.." && pwd)
[ $# -ge 2 ] || { echo "usage: $0 EXPERIMENT_DIR MISSION [RUNS]" >&2; exit 2; }
experiment=$1 mission=$2 runs=${3:-10}
case $runs in '' | *[!0-9]*) echo "$0: RUNS must be a whole number, not '$runs'" >&2; exit 2 ;; esac
case $mission in *[!a-z-]*) echo "$0: MISSION must be a built-in mission name, not '$mission'" >&2; exit 2 ;; esac
bin=${GIANDUJA:-$here/target/release/gianduja}
[ -x "$bin" ] || { echo "$0: no gianduja binary at $bin (cargo build --release -p designer)" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The models: the design model's file with one value changed or the warps appended, each edit
# checked so that a changed model file cannot silently make two identical models.
design=$here/sim-hal/models/design.toml
pseudo=$here/sim-hal/models/pseudo-reality.toml
variant() { # NAME BASE SED-EXPRESSION: model BASE renamed and edited
  local file=$work/$1.toml base=$2
  sed -e "s/^name = \"[a-z-]*\"/name = \"$1\"/" -e "$3" "$base" >"$file"
  # The name line changes (2 lines of diff); the edit must change more.
  if [ "$(diff "$base" "$file" | grep -c '^[<>]')" -lt 3 ]; then
    echo "$0: the edit for model $1 changed nothing in $base" >&2
    exit 1
  fi
}
# One difference added to the design model...
variant +wheels "$design" 's/^noise_std_dev = 0.05$/noise_std_dev = 0.15/'
variant +loss "$design" 's/^loss_probability = 0.8$/loss_probability = 0.9/'
variant +light "$design" '/^\[light\]/,/^\[/s/^noise_level = 0.05$/noise_level = 0.9/'
{ cat "$work/+light.toml"; sed -n '/^\[perturbation\./,$p' "$pseudo"; } |
  sed -e 's/^name = "+light"/name = "+warps"/' -e '/^\[light\]/,/^\[/s/^noise_level = 0.9$/noise_level = 0.05/' >"$work/+warps.toml"
grep -q '^\[perturbation.wheels\]' "$work/+warps.toml" || { echo "$0: no warps in $pseudo" >&2; exit 1; }
# ...and one taken from the pseudo-reality.
variant -wheels "$pseudo" 's/^noise_std_dev = 0.15$/noise_std_dev = 0.05/'
variant -loss "$pseudo" 's/^loss_probability = 0.9$/loss_probability = 0.8/'
variant -light "$pseudo" '/^\[light\]/,/^\[/s/^noise_level = 0.9$/noise_level = 0.05/'
variant -warps "$pseudo" '/^# Warp T/,$d'
grep -q '^\[perturbation' "$work/-warps.toml" && { echo "$0: the warps of $pseudo were not removed" >&2; exit 1; }
models=(design)
for m in +wheels +loss +light +warps -wheels -loss -light -warps; do models+=("$work/$m.toml"); done
models+=(pseudo-reality)

# The controllers: ours from the experiment, the paper's from the data file.
: >"$work/controllers"
for dir in "$experiment"/designs/*-"$mission"-*/; do
  [ -f "$dir/result.json" ] || continue
  method=$(basename "$dir" | sed -E "s/^[0-9]+-$mission-(.*)-[0-9]+$/\1/")
  echo "$method,$dir/controller.gfsm" >>"$work/controllers"
done
methods=$(cut -d, -f1 "$work/controllers" | sort -u)
[ -n "$methods" ] || { echo "$0: no finished $mission designs in $experiment" >&2; exit 1; }
for method in $methods; do
  n=0
  awk -v group="[$mission $method]" '/^\[/ { on = ($0 == group); next } on && !/^#/ && NF' \
    "$here/designer/data/paper-designs.txt" | while IFS= read -r automode; do
    n=$((n + 1))
    file=$work/paper-$method-$n.gfsm
    "$bin" -q controller import --method "$method" --automode "$automode" -o "$file"
    echo "$method (paper),$file" >>"$work/controllers"
  done
done

# Every controller in every model: one mean per design.
while IFS=, read -r group file; do
  for model in "${models[@]}"; do
    mean=$("$bin" -q evaluate "$file" --mission "$mission" --model "$model" --runs "$runs" --seed 2020 \
      --threads 2 --format csv | awk -F, 'NR > 1 { s += $3; n++ } END { printf "%.1f", s / n }')
    echo "$group,$(basename "$model" .toml),$mean"
  done
done <"$work/controllers" >"$work/means"

# Median and mean over each group's designs, per model.
printf '%-20s' "designs"
for model in "${models[@]}"; do printf ' %8s' "$(basename "$model" .toml)"; done
printf '\n'
cut -d, -f1 "$work/means" | awk '!seen[$0]++' | while IFS= read -r group; do
  printf '%-20s' "$group"
  for model in "${models[@]}"; do
    name=$(basename "$model" .toml)
    awk -F, -v g="$group" -v m="$name" '$1 == g && $2 == m { print $3 }' "$work/means" | sort -n |
      awk '{ v[NR] = $1; s += $1 } END { med = (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2;
             printf " %8.0f", med }'
  done
  printf '\n'
done
echo "each cell: the median over the group's designs of each design's mean of $runs runs, seed 2020;"
echo "+X: the design model with the pseudo-reality's X; -X: the pseudo-reality with the design model's X"
