#!/bin/bash
# The logs of benches/python_read.py (issue 22): the 20-minute proj2_tuned
# recording as MCAP, the same messages as a ROS 1 bag and as a rosbag2
# sqlite3 bag (rosbags-convert: container and serialization only, the
# messages copied across), and 20 short runs of different gains.
#
# Usage: benches/python_bench_data.sh [OUT_DIR=/work/bench] [BIN_DIR=target/release]
# Makes OUT/p20.mcap (183 MB), OUT/p20.bag (1.4 GB), OUT/p20db/p20db.db3
# (1.4 GB) and OUT/fleet20/run00..19.mcap (77 MB); the conversions take
# about 5 and 15 minutes of one core (rosbags, Python).
set -euo pipefail
out=${1:-/work/bench}
bin=${2:-target/release}
mkdir -p "$out/fleet20"
"$bin/puma-record" proj2_tuned --set duration=1200 --start-time 1700000000 -q --force -o "$out/p20.mcap"
[ -e "$out/p20.bag" ] || rosbags-convert --src "$out/p20.mcap" --dst "$out/p20.bag"
[ -e "$out/p20db" ] || rosbags-convert --src "$out/p20.mcap" --dst "$out/p20db" --dst-storage sqlite3
for i in $(seq 0 19); do
  # kp scaled by 0.60, 0.65, ... 1.55
  kp=$(python3 -c "s = 0.6 + 0.05 * $i; print('[%g,%g,%g]' % (26400 * s, 22400 * s, 1700 * s))")
  "$bin/puma-record" proj2_tuned --set duration=10 --set "gains.kp=$kp" --start-time 1700000000 \
    -q --force -o "$out/fleet20/run$(printf %02d "$i").mcap"
done
