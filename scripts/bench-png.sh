#!/usr/bin/env bash
# Benchmark of PNG writing in voxwarp rotate (not a test: the machine is
# shared and noisy).  For each volume, RUNS rounds of three jobs in turn
# (the order rotates from round to round): the same sequence as a raw
# stream to /dev/null (rendering only), with the OLD PNG settings and with
# the NEW ones.  Writing's CPU is the PNG job's CPU (user + sys) minus the
# raw job's; the ratios (new / old bytes, new / old writing CPU, PNG / raw
# wall) are taken within a round, and medians over the rounds are printed
# as a Markdown table, with the load average before and after.
#
# Usage: scripts/bench-png.sh [options]
#   --bin BIN        the voxwarp to run (build/voxwarp)
#   --old-bin BIN    the voxwarp of the old settings (--bin): another build's
#                    default against this one's (with --old '')
#   --runs N         rounds (3)
#   --frames N       frames per job (360), 512x512 (--size WxH)
#   --old 'ARGS'     rotate options of the old settings ('--png-level 6':
#                    libpng's adaptive filters at zlib level 6, the default
#                    before the measured settings)
#   --new 'ARGS'     rotate options of the new settings ('': the default)
#   --volumes LIST   any of ch2,ch2rgb,shells,brain,braingray
#                    (default ch2,shells,brain,braingray)
#   --smoke          2 frames, 1 round, 64x64: that the script runs
set -euo pipefail
cd "$(dirname "$0")/.."
bin=build/voxwarp old_bin= runs=3 frames=360 size=512x512
old='--png-level 6' new=''
volumes=ch2,shells,brain,braingray
while [ $# -gt 0 ]; do
    case "$1" in
    --bin) bin=$2; shift ;;
    --old-bin) old_bin=$2; shift ;;
    --runs) runs=$2; shift ;;
    --frames) frames=$2; shift ;;
    --size) size=$2; shift ;;
    --old) old=$2; shift ;;
    --new) new=$2; shift ;;
    --volumes) volumes=$2; shift ;;
    --smoke) runs=1 frames=2 size=64x64 ;;
    *) echo "bench-png.sh: unknown option $1" >&2; exit 2 ;;
    esac
    shift
done
[ -x "$bin" ] || { echo "bench-png.sh: no $bin (run make)" >&2; exit 2; }
old_bin=${old_bin:-$bin}
[ -x "$old_bin" ] || { echo "bench-png.sh: no $old_bin" >&2; exit 2; }
command -v /usr/bin/time >/dev/null || { echo "bench-png.sh: needs /usr/bin/time" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

volume_args() {
    case "$1" in
    ch2) echo "tests/data/ch2.nii.gz --preset mri-head" ;;
    ch2rgb) echo "tests/data/ch2.nii.gz --preset mri-head --color rgb" ;;
    shells) echo "tests/data/1C3W_10.mrc --preset density-shells" ;;
    brain) echo "tests/data/brainsmall.den --preset mri-head --color rgb" ;;
    braingray) echo "tests/data/brainsmall.den --preset mri-head" ;;
    *) echo "bench-png.sh: unknown volume $1" >&2; exit 2 ;;
    esac
}
median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

# run MODE VOLUME: one job; leaves "wall cpu bytes" in $tmp/last
run() {
    local mode=$1 vol=$2 t0 t1 bytes=0
    # shellcheck disable=SC2046
    set -- $(volume_args "$vol")
    rm -rf "$tmp/f"
    mkdir "$tmp/f"
    t0=$(date +%s.%N)
    case "$mode" in
    raw) /usr/bin/time -f '%U %S' -o "$tmp/cpu" "$bin" rotate "$@" --frames "$frames" \
            --size "$size" --quiet -o - --raw >/dev/null ;;
    # shellcheck disable=SC2086
    old) /usr/bin/time -f '%U %S' -o "$tmp/cpu" "$old_bin" rotate "$@" --frames "$frames" \
            --size "$size" --quiet -o "$tmp/f/f_%04d.png" $old ;;
    # shellcheck disable=SC2086
    new) /usr/bin/time -f '%U %S' -o "$tmp/cpu" "$bin" rotate "$@" --frames "$frames" \
            --size "$size" --quiet -o "$tmp/f/f_%04d.png" $new ;;
    esac
    t1=$(date +%s.%N)
    [ "$mode" = raw ] || bytes=$(cat "$tmp"/f/*.png | wc -c)
    echo "$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }') $(awk '{ print $1 + $2 }' "$tmp/cpu") $bytes" >"$tmp/last"
}

echo "PNG writing in voxwarp rotate: $frames frames of $size per job, $runs rounds (medians)"
echo "old: '${old:-(default)}' ($old_bin)   new: '${new:-(default)}' ($bin)"
echo "machine: $(nproc) cores, $(sed -n 's/^model name[^:]*: //p' /proc/cpuinfo | head -n 1)"
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo
echo "| volume | bytes/frame old | new | new/old | writing CPU ms/frame old | new | new/old | writing share of CPU old | new | wall s raw | old | new | new/raw wall |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for vol in ${volumes//,/ }; do
    : >"$tmp/rounds"
    for r in $(seq 1 "$runs"); do
        case $((r % 3)) in
        1) order="raw old new" ;;
        2) order="new raw old" ;;
        0) order="old new raw" ;;
        esac
        for m in $order; do
            run "$m" "$vol"
            read -r "${m}_wall" "${m}_cpu" "${m}_bytes" <"$tmp/last"
        done
        # per round: bytes/frame, writing ms/frame, writing share, walls, ratios
        awk -v f="$frames" -v rw="$raw_wall" -v rc="$raw_cpu" \
            -v ow="$old_wall" -v oc="$old_cpu" -v ob="$old_bytes" \
            -v nw="$new_wall" -v nc="$new_cpu" -v nb="$new_bytes" 'BEGIN {
            # (CPU times are in 10 ms steps: tiny runs give 0, guarded)
            ow_ms = (oc - rc) / f * 1000; nw_ms = (nc - rc) / f * 1000
            print ob / f, nb / f, nb / ob, ow_ms, nw_ms, (ow_ms > 0 ? nw_ms / ow_ms : 0),
                  (oc > 0 ? (oc - rc) / oc : 0), (nc > 0 ? (nc - rc) / nc : 0),
                  rw, ow, nw, (rw > 0 ? nw / rw : 0) }' >>"$tmp/rounds"
    done
    row="| $vol"
    for c in $(seq 1 12); do
        v=$(awk -v c="$c" '{ print $c }' "$tmp/rounds" | median)
        case $c in
        1|2) row="$row | $(printf '%.0f' "$v")" ;;
        3|6|12) row="$row | $(printf '%.3f' "$v")" ;;
        7|8) row="$row | $(awk -v v="$v" 'BEGIN { printf "%.0f%%", v * 100 }')" ;;
        *) row="$row | $(printf '%.2f' "$v")" ;;
        esac
    done
    echo "$row |"
done
echo
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
