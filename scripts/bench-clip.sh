#!/usr/bin/env bash
# bench-clip.sh - what a clip plane costs in shear-warp: render time per
# frame of a turn of ch2 (tests/data/ch2.nii.gz, preset mri-head, 12 views
# 30 degrees apart at elevation 0, so that no view builds intermediate
# slices, whose one-time cost would hide the frames'; one thread, one
# job) with no plane, with a plane that
# clips nothing (200 mm beyond the center), with one through the center
# fixed to the volume (half the head removed, the cut turning with it) and
# one fixed to the camera (the picture's right half removed).  The four
# run interleaved, REPS times each, and the figures are medians over the
# runs, so load on a shared machine falls on all alike.
#
#   bash scripts/bench-clip.sh [--reps N] [--size 256] [--bin build/voxwarp]
set -euo pipefail
cd "$(dirname "$0")/.."
reps=5 size=256 bin=build/voxwarp
while [ $# -gt 0 ]; do
    case "$1" in
        --reps) reps=$2; shift 2 ;;
        --size) size=$2; shift 2 ;;
        --bin) bin=$2; shift 2 ;;
        *) echo "usage: $0 [--reps N] [--size N] [--bin BIN]" >&2; exit 2 ;;
    esac
done
[ -x "$bin" ] || { echo "bench-clip.sh: no $bin (run make first)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
frames=12
names=(none nothing half camera)
clips=("" "--clip 1,0,0:200" "--clip 1,0,0" "--clip 1,0,0:camera")
med() { sort -g | awk '{v[NR] = $1} END {print NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }
for ((r = 0; r < reps; r++)); do
    for n in 0 1 2 3; do
        # shellcheck disable=SC2086
        "$bin" rotate tests/data/ch2.nii.gz --preset mri-head --frames $frames --elevation 0 \
            --threads 1 --jobs 1 --size "$size" ${clips[$n]} -o "$tmp/f%02d.png" --json |
            sed -n 's/.*"render": \([0-9.e+-]*\).*/\1/p' |
            awk -v f=$frames '{printf "%.3f\n", 1000 * $1 / f}' >>"$tmp/${names[$n]}"
    done
done
a=$(med <"$tmp/none") b=$(med <"$tmp/nothing") c=$(med <"$tmp/half") d=$(med <"$tmp/camera")
printf 'ch2 %dx%d, shear-warp, 1 thread, median of %d runs (ms per frame):\n' "$size" "$size" "$reps"
printf '  no plane %s | plane clipping nothing %s (%.3fx)\n' "$a" "$b" "$(echo "$b / $a" | bc -l)"
printf '  through the center, volume-fixed %s (%.3fx) | camera-fixed %s (%.3fx)\n' \
    "$c" "$(echo "$c / $a" | bc -l)" "$d" "$(echo "$d / $a" | bc -l)"
