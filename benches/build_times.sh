#!/usr/bin/env bash
# Clean-build times of two commits, one after the other on this machine
# (issue 13, goal 4): `cargo build --release --workspace` and
# `cargo test --workspace --no-run` (the tests' debug build), each from an
# empty target directory, in the order release A, release B, test A,
# test B. Crates already downloaded are not fetched again (offline
# registry cache); nothing else is shared between the builds.
#
# Usage: benches/build_times.sh [REV_A] [REV_B]
#   default REV_A: the commit before polars lost `lazy` and `abs` (25fb3a2^)
#   default REV_B: HEAD
# Prints a Markdown table for BENCHMARKS.md with the load average.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
a=${1:-25fb3a2^}
b=${2:-HEAD}
work=$(mktemp -d /tmp/pumalab-build-times.XXXXXX)
trap 'cd "$here"; git worktree remove --force "$work/a" 2>/dev/null || true; git worktree remove --force "$work/b" 2>/dev/null || true; rm -rf "$work"' EXIT
cd "$here"
git worktree add --detach "$work/a" "$a" >/dev/null 2>&1
git worktree add --detach "$work/b" "$b" >/dev/null 2>&1
declare -A wall load
measure() { # name dir args...
  local name=$1 dir=$2
  shift 2
  rm -rf "$dir/target"
  local l0 t0 t1
  l0=$(cut -d' ' -f1-3 /proc/loadavg)
  t0=$(date +%s.%N)
  (cd "$dir" && CARGO_TARGET_DIR="$dir/target" cargo "$@" >"$work/$name.log" 2>&1)
  t1=$(date +%s.%N)
  wall[$name]=$(echo "$t1 - $t0" | bc)
  load[$name]="$l0 / $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "$name: ${wall[$name]} s" >&2
}
measure release_a "$work/a" build --release --workspace
measure release_b "$work/b" build --release --workspace
measure test_a "$work/a" test --workspace --no-run
measure test_b "$work/b" test --workspace --no-run
ra=$(git rev-parse --short "$a")
rb=$(git rev-parse --short "$b")
echo
echo "| build | $ra | $rb | $rb / $ra |"
echo "|---|---|---|---|"
for k in release test; do
  x=${wall[${k}_a]}
  y=${wall[${k}_b]}
  printf '| clean %s | %.0f s (%d min %02d s) | %.0f s (%d min %02d s) | %.2f |\n' \
    "$k" "$x" "$(echo "$x / 60" | bc)" "$(echo "$x % 60 / 1" | bc)" \
    "$y" "$(echo "$y / 60" | bc)" "$(echo "$y % 60 / 1" | bc)" "$(echo "$y / $x" | bc -l)"
done
echo
for k in release_a release_b test_a test_b; do
  echo "- $k: load average ${load[$k]} (before / after)"
done
