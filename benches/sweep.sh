#!/usr/bin/env bash
# Sweep benchmark: a 100-run sweep (10 kp scales x 10 kv scales) of 10 s
# proj2_tuned runs, recorded and analyzed by the release binary with
# --jobs 1 and --jobs 2; prints the wall time of each and the speed-up.
#
#   bash benches/sweep.sh            # 100 runs of 10 s (about 2 x 1 min on 2 cores)
#   RUNS_SIDE=4 DURATION=2 bash benches/sweep.sh   # a quick check: 16 runs of 2 s
#   REPEAT=3 bash benches/sweep.sh   # each setting 3 times, interleaved; the fastest counts
#                                    # (for a busy machine)
#
# The outputs go to a temporary directory, removed at the end (KEEP=1 keeps it).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

SIDE="${RUNS_SIDE:-10}"
DURATION="${DURATION:-10}"
JOBS_LIST="${JOBS_LIST:-1 2}"
REPEAT="${REPEAT:-1}"

cargo build --release --quiet -p puma-analyze
BIN="$PWD/target/release/puma-analyze"

# SIDE scales from 0.25 to 2 (geometric), for kp and for kv.
scales=$(python3 -c "n=$SIDE; print(','.join(f'{0.25 * 8 ** (i / max(n - 1, 1)):.4g}' for i in range(n)))" 2>/dev/null \
    || awk -v n="$SIDE" 'BEGIN { for (i = 0; i < n; i++) printf "%s%.4g", (i ? "," : ""), 0.25 * 8 ^ (i / (n > 1 ? n - 1 : 1)) }')

out=$(mktemp -d "${TMPDIR:-/tmp}/pumalab-sweep-bench.XXXXXX")
if [[ "${KEEP:-0}" != 1 ]]; then
    trap 'rm -rf "$out"' EXIT
fi

runs=$((SIDE * SIDE))
load_before=$(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || echo '?')
echo "sweep benchmark: $runs runs of proj2_tuned, $DURATION s each ($(nproc) cores, $(date -u +%Y-%m-%d))"
echo "grid: kp_scale=$scales kv_scale=$scales"
declare -A wall
TIMEFORMAT='%R %U %S'
for rep in $(seq "$REPEAT"); do
    for jobs in $JOBS_LIST; do
        rm -rf "$out/jobs$jobs"
        t=$( { time "$BIN" --quiet sweep proj2_tuned --set "duration=$DURATION" \
            --grid "kp_scale=$scales" --grid "kv_scale=$scales" \
            --jobs "$jobs" -o "$out/jobs$jobs" > "$out/jobs$jobs.txt"; } 2>&1 )
        read -r real user sys <<< "$t"
        if [[ -z "${wall[$jobs]:-}" ]] || awk -v a="$real" -v b="${wall[$jobs]}" 'BEGIN { exit !(a < b) }'; then
            wall[$jobs]=$real
        fi
        awk -v w="$real" -v u="$user" -v s="$sys" -v n="$runs" -v j="$jobs" -v r="$rep" \
            'BEGIN { printf "--jobs %s (try %s): %.2f s wall (%.3f s per run), %.2f s CPU (user %.2f + sys %.2f)\n", j, r, w, w / n, u + s, u, s }'
    done
done
echo "$(head -1 "$out/jobs${JOBS_LIST%% *}.txt")"
echo "load average before: $load_before; after: $(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || echo '?')"
first=$(echo "$JOBS_LIST" | awk '{ print $1 }')
for jobs in $JOBS_LIST; do
    [[ "$jobs" == "$first" ]] && continue
    awk -v a="${wall[$first]}" -v b="${wall[$jobs]}" -v j="$jobs" -v f="$first" \
        'BEGIN { printf "fastest: --jobs %s %.2f s, --jobs %s %.2f s; speed-up %.2fx\n", f, a, j, b, a / b }'
done
if cmp -s "$out/jobs$first/sweep.csv" "$out/jobs${JOBS_LIST##* }/sweep.csv"; then
    echo "sweep.csv identical across --jobs"
else
    echo "warning: sweep.csv differs across --jobs" >&2
fi
