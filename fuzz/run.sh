#!/usr/bin/env bash
# Run one fuzz target with the project's limits:
#
#   fuzz/run.sh TARGET [SECONDS] [more libFuzzer flags]
#
# TARGET: ros2msg_parse, cdr_decode, cdr_schema, ingest, ingest_ros1 or
# ingest_sqlite3; SECONDS: 600 by
# default. Copies the committed seeds (fuzz/seeds/TARGET) into the working
# corpus (fuzz/corpus/TARGET, git-ignored) first; crashes land in
# fuzz/artifacts/TARGET. Needs cargo-fuzz (`cargo install cargo-fuzz`);
# RUSTC_BOOTSTRAP=1 lets a stable toolchain take cargo-fuzz's nightly flags.
set -euo pipefail
cd "$(dirname "$0")"
target=${1:?usage: fuzz/run.sh TARGET [SECONDS] [libFuzzer flags]}
secs=${2:-600}
shift $(($# >= 2 ? 2 : 1))
mkdir -p "corpus/$target"
cp -n "seeds/$target"/* "corpus/$target/"
case $target in
    ros2msg_parse | cdr_schema) dict=(-dict=dicts/ros2msg.dict) ;;
    ingest) dict=(-dict=dicts/mcap.dict) ;;
    ingest_ros1) dict=(-dict=dicts/ros1.dict) ;;
    *) dict=() ;;
esac
RUSTC_BOOTSTRAP=1 exec cargo fuzz run --codegen-units 16 "$target" "corpus/$target" -- \
    -max_total_time="$secs" -rss_limit_mb=2048 -malloc_limit_mb=512 -timeout=10 \
    -print_final_stats=1 "${dict[@]}" "$@"
