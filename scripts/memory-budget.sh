#!/usr/bin/env bash
# Peak resident memory of `voxwarp rotate` against the memory the job
# needs: raw volume + run-length encoded classified volume + images
# (the aim: peak RSS within 1.25x of that sum).
#
#   scripts/memory-budget.sh [VOLUME ...]   default: ch2 and a 256^3 phantom
#   VW_BIN=build-nooiio/voxwarp scripts/memory-budget.sh   another build
#   MB_ARGS="--color rgb" scripts/memory-budget.sh         extra rotate options
#
# For each volume: `voxwarp rotate` of 36 frames (256x256 PNGs, one job so
# that one image is held) under /usr/bin/time -v.  Prints, in MiB:
#   raw      the volume as read (voxels x bytes per voxel)
#   dense    the dense classified volume (2 bytes per gray voxel, 4 RGB):
#            for reference; rotate does not make it (vw_rle_classify)
#   rle      the three run-length encodings (--json encoding_bytes, the sum
#            of vw_rle_bytes over the axes)
#   images   the frame held (width x height x channels)
#   lib      the library's own peak (--json memory_peak_bytes: volume,
#            working slices, encodings, renderer buffers)
#   RSS      the process's peak resident set (also the program, libc,
#            libpng, zlib, thread stacks)
#   ratio    RSS / (raw + rle + images); the goal is <= 1.25
# Needs GNU time (Debian package `time`).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${VW_BIN:-build/voxwarp}
[ -x "$bin" ] || make -j2 >/dev/null
[ -x /usr/bin/time ] || { echo "memory-budget.sh: needs /usr/bin/time (apt-get install time)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
read -r -a extra <<<"${MB_ARGS:-}"

vols=("$@")
if [ ${#vols[@]} -eq 0 ]; then
    vols+=(tests/data/ch2.nii.gz)
    "$bin" phantom shells --size 256 -o "$tmp/shells256.nrrd"
    vols+=("$tmp/shells256.nrrd")
fi

mib() { awk -v b="$1" 'BEGIN { printf "%.1f", b / 1048576 }'; }
printf '%-18s %7s %7s %7s %7s %7s %7s %6s\n' volume raw dense rle images lib RSS ratio
for v in "${vols[@]}"; do
    info=$("$bin" info --json "$v")
    voxels=$(sed -n 's/.*"voxels": \([0-9]*\).*/\1/p' <<<"$info")
    type=$(sed -n 's/.*"type": "\([a-z0-9]*\)".*/\1/p' <<<"$info")
    case "$type" in u8|i8) b=1 ;; u16|i16) b=2 ;; u32|i32|f32) b=4 ;; f64) b=8 ;; *) b=0 ;; esac
    raw=$((voxels * b))
    /usr/bin/time -v -o "$tmp/time" "$bin" rotate "$v" -o "$tmp/f_%03d.png" --frames 36 \
        --size 256 --jobs 1 --json --quiet ${extra[@]+"${extra[@]}"} >"$tmp/json"
    channels=$(sed -n 's/.*"channels": \([0-9]*\).*/\1/p' "$tmp/json")
    dense=$((voxels * (channels + 1)))
    images=$((256 * 256 * channels))
    rss=$(($(sed -n 's/.*Maximum resident set size (kbytes): //p' "$tmp/time") * 1024))
    lib=$(sed -n 's/.*"memory_peak_bytes": \([0-9]*\).*/\1/p' "$tmp/json")
    rle=$(sed -n 's/.*"encoding_bytes": \([0-9]*\).*/\1/p' "$tmp/json")
    sum=$((raw + rle + images))
    printf '%-18s %7s %7s %7s %7s %7s %7s %6s\n' "$(basename "$v")" "$(mib $raw)" \
        "$(mib $dense)" "$(mib "$rle")" "$(mib $images)" "$(mib "$lib")" "$(mib $rss)" \
        "$(awk -v r=$rss -v s=$sum 'BEGIN { printf "%.2f", r / s }')"
    rm -f "$tmp"/f_*.png
done
