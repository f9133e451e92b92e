#!/usr/bin/env bash
# Peak resident memory of `voxwarp rotate` against the memory the job
# needs: raw volume + classified volume + images (goal: peak within 1.25x).
#
#   scripts/memory-budget.sh [VOLUME ...]   default: ch2 and a 256^3 phantom
#   VW_BIN=build-nooiio/voxwarp scripts/memory-budget.sh   another build
#
# For each volume: `voxwarp rotate` of 36 frames (256x256 gray PNGs, one
# job so that one image is held) under /usr/bin/time -v.  Prints the raw
# volume size (voxels x bytes per voxel), the classified volume (2 bytes per
# gray voxel), the images, their sum, the library's own peak (--json
# memory_peak_bytes: volume, prep copies, classified volume, encodings,
# buffers), the process's peak RSS (which also counts the program, libc,
# libpng and zlib), and RSS / sum.  Needs GNU time (Debian package `time`).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${VW_BIN:-build/voxwarp}
[ -x "$bin" ] || make -j2 >/dev/null
[ -x /usr/bin/time ] || { echo "memory-budget.sh: needs /usr/bin/time (apt-get install time)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

vols=("$@")
if [ ${#vols[@]} -eq 0 ]; then
    for f in ../shared/data/ch2.nii.gz tests/data/ch2.nii.gz; do
        [ -f "$f" ] && { vols+=("$f"); break; }
    done
    "$bin" phantom shells --size 256 -o "$tmp/shells256.nrrd"
    vols+=("$tmp/shells256.nrrd")
fi

mib() { awk -v b="$1" 'BEGIN { printf "%.1f", b / 1048576 }'; }
printf '%-18s %9s %9s %8s %9s %9s %9s %6s\n' volume "raw MiB" "class MiB" "img MiB" \
    "sum MiB" "lib peak" "RSS MiB" "ratio"
for v in "${vols[@]}"; do
    info=$("$bin" info --json "$v")
    voxels=$(sed -n 's/.*"voxels": \([0-9]*\).*/\1/p' <<<"$info")
    type=$(sed -n 's/.*"type": "\([a-z0-9]*\)".*/\1/p' <<<"$info")
    case "$type" in u8|i8) b=1 ;; u16|i16) b=2 ;; u32|i32|f32) b=4 ;; f64) b=8 ;; *) b=0 ;; esac
    raw=$((voxels * b))
    classified=$((voxels * 2))
    images=$((256 * 256))
    sum=$((raw + classified + images))
    /usr/bin/time -v -o "$tmp/time" "$bin" rotate "$v" -o "$tmp/f_%03d.png" --frames 36 \
        --size 256 --jobs 1 --json --quiet >"$tmp/json"
    rss=$(($(sed -n 's/.*Maximum resident set size (kbytes): //p' "$tmp/time") * 1024))
    lib=$(sed -n 's/.*"memory_peak_bytes": \([0-9]*\).*/\1/p' "$tmp/json")
    printf '%-18s %9s %9s %8s %9s %9s %9s %6s\n' "$(basename "$v")" "$(mib $raw)" \
        "$(mib $classified)" "$(mib $images)" "$(mib $sum)" "$(mib "$lib")" "$(mib $rss)" \
        "$(awk -v r=$rss -v s=$sum 'BEGIN { printf "%.2f", r / s }')"
    rm -f "$tmp"/f_*.png
done
