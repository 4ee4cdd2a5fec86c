#!/usr/bin/env bash
# Whether a planner change keeps the search as it was: solves 15 generated problems (every
# kitting family at 256 and 1,024 parts, and the classic families) with the `solve` example and
# prints each one's evaluations, plan cost and a hash of the plan, then diffs that against
# `evaluations.txt` beside this script. A change meant to make evaluations cheaper, not fewer,
# must leave the diff empty; one that changes the search should update the file, and say so.
#
#   planner/scripts/same-evaluations.sh          # compare
#   planner/scripts/same-evaluations.sh --write  # record the current figures
set -euo pipefail
mode="${1:-compare}"
here="$(cd "$(dirname "$0")" && pwd)"
cd "$here/../.."
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
# The bench crate's dependencies print upstream warnings; show the log only if a build fails.
for example in "planner solve" "kitfleet-bench family"; do
  set -- $example
  cargo build -q --release -p "$1" --example "$2" 2>"$work/build.log" || {
    cat "$work/build.log"
    exit 1
  }
done
target="${CARGO_TARGET_DIR:-target}/release/examples"
problems=(
  "tied numeric 256" "tied numeric 1024" "tied strips 1024"
  "slots strips 256" "slots numeric 1024" "many strips 256" "many numeric 1024"
  "gripper strips 100" "logistics strips 20" "logistics strips 40" "blocksworld strips 40"
  "depots strips 10" "depots strips 20" "miconic strips 60" "childsnack strips 10"
)
out="$work/evaluations.txt"
for spec in "${problems[@]}"; do
  set -- $spec
  dir="$work/$1-$2-$3"
  mkdir -p "$dir"
  "$target/family" "$1" "$2" "$3" "$dir"
  plan="$("$target/solve" "$dir/domain.pddl" "$dir/problem.pddl" 2>"$dir/stats")"
  evaluated="$(grep -o 'evaluated: [0-9]*' "$dir/stats" | cut -d' ' -f2)"
  cost="$(grep -o 'cost = [0-9.]*' <<<"$plan" | cut -d' ' -f3)"
  echo "$1 $2 $3 evaluated $evaluated cost $cost plan $(md5sum <<<"$plan" | cut -c1-8)" >>"$out"
done
if [ "$mode" = "--write" ]; then
  cp "$out" "$here/evaluations.txt"
  echo "wrote $here/evaluations.txt"
else
  diff "$here/evaluations.txt" "$out" && echo "same evaluations, costs and plans on ${#problems[@]} problems"
fi
