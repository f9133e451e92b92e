#!/usr/bin/env bash
# Benchmark of voxwarp rotate (not a test: the machine is shared and noisy).
# 360 frames at 512x512 of ch2 (181x217x181 T1 MRI) with the mri-head
# preset, written as PNG files; prints the median over RUNS runs of the wall
# time with the precompute (read, prep, classify, run-length encode) and
# without it, and the frames per second, for a few configurations:
#   frames-parallel, PNG level 1   (--jobs = cores: a frame per thread)
#   frames-parallel, PNG level 6   (the default level, same bytes as render)
#   scanline-parallel, PNG level 1 (--jobs 1: one frame at a time, rendered
#                                   with all threads, then encoded)
#   y4m to /dev/null               (no PNG encoding at all)
# Usage: scripts/bench-rotate.sh [BIN]     (RUNS=3 FRAMES=360 SIZE=512x512)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-build/voxwarp}
data=${DATA:-tests/data/ch2.nii.gz}
runs=${RUNS:-3}
frames=${FRAMES:-360}
size=${SIZE:-512x512}
preset=${PRESET:-mri-head}
[ -x "$bin" ] || { echo "bench-rotate.sh: no $bin (run make)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# value of a numeric "key" in a --json summary
field() { sed -n "s/.*\"$1\": \([0-9.e+-]*\).*/\1/p" "$2" | head -n 1; }
median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

echo "voxwarp rotate benchmark: $frames frames, $size, $data, --preset $preset"
echo "machine: $(nproc) cores, $(sed -n 's/^model name[^:]*: //p' /proc/cpuinfo | head -n 1)"
echo "date: $(date -u '+%Y-%m-%d %H:%M UTC'), runs: $runs (medians)"
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg) (other work on the machine slows the wall times)"
printf '%-34s %10s %10s %10s %8s %9s\n' configuration "wall(s)" "frames(s)" "precomp(s)" "fps" "cpu(s)"

bench() {
    local name=$1; shift
    local walls=() fr=() pre=() fps=() cpu=()
    for r in $(seq 1 "$runs"); do
        rm -rf "$tmp/frames"
        local t0 t1
        t0=$(date +%s.%N)
        /usr/bin/time -f '%U %S' -o "$tmp/cpu" "$bin" rotate "$data" --preset "$preset" \
            --size "$size" --frames "$frames" --quiet --json "$@" >"$tmp/summary.json"
        t1=$(date +%s.%N)
        cpu+=("$(awk '{ print $1 + $2 }' "$tmp/cpu")")
        walls+=("$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')")
        fr+=("$(field frames_seconds "$tmp/summary.json")")
        pre+=("$(field precompute_seconds "$tmp/summary.json")")
        fps+=("$(field fps "$tmp/summary.json")")
    done
    printf '%-34s %10.3f %10.3f %10.3f %8.1f %9.3f\n' "$name" \
        "$(printf '%s\n' "${walls[@]}" | median)" "$(printf '%s\n' "${fr[@]}" | median)" \
        "$(printf '%s\n' "${pre[@]}" | median)" "$(printf '%s\n' "${fps[@]}" | median)" \
        "$(printf '%s\n' "${cpu[@]}" | median)"
}

y4m() {
    local name=$1; shift
    local fr=() cpu=()
    for r in $(seq 1 "$runs"); do
        # --json cannot share stdout with the stream: time the frames by hand
        local t0 t1
        t0=$(date +%s.%N)
        /usr/bin/time -f '%U %S' -o "$tmp/cpu" "$bin" rotate "$data" --preset "$preset" \
            --size "$size" --frames "$frames" --quiet -o - --y4m "$@" >/dev/null
        t1=$(date +%s.%N)
        fr+=("$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')")
        cpu+=("$(awk '{ print $1 + $2 }' "$tmp/cpu")")
    done
    printf '%-34s %10.3f %10s %10s %8s %9.3f\n' "$name" "$(printf '%s\n' "${fr[@]}" | median)" - - - \
        "$(printf '%s\n' "${cpu[@]}" | median)"
}

bench "frames-parallel, png level 1" -o "$tmp/frames/f_%04d.png" --png-level 1
bench "frames-parallel, png level 6" -o "$tmp/frames/f_%04d.png"
bench "scanline-parallel, png level 1" -o "$tmp/frames/f_%04d.png" --png-level 1 --jobs 1
y4m "y4m stream to /dev/null"
echo "wall = whole command; frames = after the precompute; precomp = read + prep +"
echo "classify + run-length encoding, as reported by --json; cpu = user + system"
echo "seconds of the whole command (wall ~ cpu / cores on an idle machine)."
