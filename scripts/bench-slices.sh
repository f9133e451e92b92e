#!/usr/bin/env bash
# bench-slices.sh - what the automatic intermediate slices cost: shear-warp
# frame time with --slices auto against off (the default), on the
# benchmark's volumes and views (scripts/bench.sh: brainsmall, ch2, lung1,
# ml256; 36 views 10 degrees apart at elevation 20; thresholds 0.95 /
# 0.05; its value and gradient ramps), one thread, gray and RGB, 256^2
# and 512^2, supersampling off (as the benchmark runs it: one intermediate
# pixel per voxel, which for lung1's 5 mm slices changes the cost most).
# The two settings run interleaved, REPS times each, and the
# figures are medians (the median over the views of each run, then the
# median over the runs), so load on a shared machine falls on both alike.
# Also: the denser encodings' bytes against the encodings', and their
# build time (the first oblique view of each principal axis on a fresh
# renderer of a fresh encoding, less the same views again: the renderers
# of one encoding share its denser encodings).
#
#   bash scripts/bench-slices.sh [--reps N] [--volumes a,b,...] [--sizes 256,512]
#
# Builds build-nooiio/swcheck (scripts/swcheck.c) as scripts/validate.sh
# does; lung1 is used when scripts/fetch-samples.sh has fetched it into
# samples/ (or $VW_SAMPLES), skipped with a note otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."
reps=3 volumes=brainsmall,ch2,lung1,ml256 sizes=256,512 colors="gray rgb"
while [ $# -gt 0 ]; do
    case "$1" in
        --reps) reps=$2; shift 2 ;;
        --volumes) volumes=$2; shift 2 ;;
        --sizes) sizes=$2; shift 2 ;;
        --colors) colors=$2; shift 2 ;;
        *) echo "usage: $0 [--reps N] [--volumes a,b,...] [--sizes 256,512] [--colors 'gray rgb']" >&2
           exit 2 ;;
    esac
done
B=build-nooiio
make -s -j2 OIIO=0 $B/libvoxwarp.a
LIBS=$(sed -n 's/.* LDLIBS=\(.*\) OIIO_CFLAGS=.*/\1/p' $B/config)
# shellcheck disable=SC2086
cc -std=c11 -O2 -Wall -Wextra -D_DEFAULT_SOURCE -Iinclude -Isrc -o $B/swcheck scripts/swcheck.c \
    $B/libvoxwarp.a ${LIBS:--lpng -lz -lm -pthread}

# name | volume | swcheck options (scripts/bench/run.py's VOLUMES)
cases=(
    "brainsmall|tests/data/brainsmall.den|--up 0 --ramp 0:0,24:1 --gradient-ramp 0:0,5:0,20:1"
    "ch2|tests/data/ch2.nii.gz|--up 2 --ramp 20:0,50:1 --gradient-ramp 0:0,5:0,20:1"
    "lung1|${VW_SAMPLES:-samples}/lung1_image.nrrd|--up 2 --window -1000,1000 --ramp 80:0,110:1 --gradient-ramp 0:0,5:0,20:1"
    "ml256|ml:256|--up 2 --window 0,255 --ramp 108:0,128:1,148:0 --gradient-ramp 0:0,1:0,4:1"
)
med() { sort -g | awk '{v[NR] = $1} END {print NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }
printf '%-11s %-5s %5s %12s %12s %8s %12s %12s %8s\n' volume color size "off cpu ms" "auto cpu ms" \
    ratio "off wall ms" "auto wall ms" ratio
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for c in "${cases[@]}"; do
    IFS='|' read -r name vol opts <<<"$c"
    case ",$volumes," in *",$name,"*) ;; *) continue ;; esac
    if [ "${vol#ml:}" = "$vol" ] && [ ! -f "$vol" ]; then
        printf '%-11s (%s not found: sh scripts/fetch-samples.sh; skipped)\n' "$name" "$vol"
        continue
    fi
    for color in $colors; do
        for size in ${sizes//,/ }; do
            for r in $(seq "$reps"); do
                for s in 1 0; do
                    # shellcheck disable=SC2086
                    $B/swcheck time $opts --color "$color" --size "$size" --threads 1 \
                        --supersample 1 --slices "$s" "$vol" >"$tmp/$s.$r"
                done
            done
            f() { for r in $(seq "$reps"); do awk -v k="$2" '$1 == "time" {
                for (i = 2; i < NF; i++) if ($i == k) print $(i + 1) }' "$tmp/$1.$r"; done | med; }
            oc=$(f 1 median_cpu_ms) ac=$(f 0 median_cpu_ms)
            ow=$(f 1 median_ms) aw=$(f 0 median_ms)
            printf '%-11s %-5s %5s %12.3f %12.3f %8.2f %12.3f %12.3f %8.2f\n' "$name" "$color" \
                "$size" "$oc" "$ac" "$(awk -v a="$ac" -v b="$oc" 'BEGIN {print a / b}')" "$ow" "$aw" \
                "$(awk -v a="$aw" -v b="$ow" 'BEGIN {print a / b}')"
        done
        awk -v name="$name" -v color="$color" '$1 == "slices_build" {
            printf "%-11s %-5s the denser encodings: %.1f MB (the encodings: %.1f MB, x %.2f), " \
                "built in %.0f ms cpu\n", name, color, $5 / 1e6, $7 / 1e6, $5 / $7, $3 }' \
            "$tmp/0.1"
    done
done
