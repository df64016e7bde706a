#!/usr/bin/env bash
# `simulate --json` and `--csv` of two builds, byte for byte, for every preset, each also on a
# low rail (the adhesion figures): what a change that must not move the method is checked by.
#   scripts/same-simulate.sh OLD_BINARY [NEW_BINARY]   (NEW: target/release/emu-brake)
# Prints one line a case and the count that differ; exits 1 if any does.
set -euo pipefail
old=${1:?usage: same-simulate.sh OLD_BINARY [NEW_BINARY]}
new=${2:-target/release/emu-brake}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
differ=0 cases=0
for preset in $("$new" presets | awk '{print $1}'); do
  for rail in none low; do
    extra=()
    [ "$rail" = none ] || extra=(--rail "$rail")
    for b in old new; do
      bin=$old; [ $b = new ] && bin=$new
      "$bin" simulate --preset "$preset" "${extra[@]}" --json --csv "$out/$b.csv" > "$out/$b.json"
    done
    cases=$((cases + 1))
    if cmp -s "$out/old.json" "$out/new.json" && cmp -s "$out/old.csv" "$out/new.csv"; then
      echo "same    $preset rail=$rail"
    else
      echo "DIFFER  $preset rail=$rail"
      differ=$((differ + 1))
    fi
  done
done
echo "$cases cases, $differ differ"
[ "$differ" = 0 ]
