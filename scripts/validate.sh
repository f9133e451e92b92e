#!/usr/bin/env bash
# validate.sh - shear-warp against the ray caster on real volumes and
# phantoms.  For each volume: PSNR over 64 view directions spread
# over the sphere (median, worst, worst view), and a rotation through the
# principal-axis switch (11 frames 1 degree apart around it: 40..50 degrees
# of azimuth for cubic voxels; the largest frame-to-frame RMSE against the
# median, for both renderers).
#
#   bash scripts/validate.sh [--views N] [--size N] [--threads N] [--quick]
#
# Builds build-nooiio/libvoxwarp.a (the C core only, so a plain cc links
# it) and build-nooiio/swcheck (scripts/swcheck.c).  Both
# renderers use the same classified volume (8-bit window, opacity = value
# ramp x gradient ramp, diffuse shading), the same camera, the same
# thresholds (0.95 early termination, 0.05 minimum opacity), and the ray
# caster samples at the sheared slice spacing.  Shear-warp uses its
# default (automatic) supersampling: lung1 (5 mm slices) and sphere64z3
# (voxels 3 units tall) are supersampled, the rest not.  Goal: median >=
# 35 dB and worst >= 30 dB per volume.  Takes a few minutes (the ray
# caster).
set -euo pipefail
cd "$(dirname "$0")/.."
views=64 size=256 threads=0 quick=0
while [ $# -gt 0 ]; do
    case "$1" in
        --views) views=$2; shift 2 ;;
        --size) size=$2; shift 2 ;;
        --threads) threads=$2; shift 2 ;;
        --quick) quick=1; shift ;;
        *) echo "usage: $0 [--views N] [--size N] [--threads N] [--quick]" >&2; exit 2 ;;
    esac
done
B=build-nooiio
make -s -j2 OIIO=0 $B/libvoxwarp.a
LIBS=$(pkg-config --libs libpng zlib 2>/dev/null || echo -lpng -lz)
cc -std=c11 -O2 -Wall -Wextra -D_DEFAULT_SOURCE -Iinclude -Isrc -o $B/swcheck scripts/swcheck.c \
    $B/libvoxwarp.a $LIBS -lm -pthread

# name | volume (sample:NAME is tests/data/NAME or samples/NAME, fetched by
# scripts/fetch-samples.sh when needed) | options
cases=(
    "brainsmall|sample:brainsmall.den|--spacing 1,1,1.3 --window 0,255 --up 1"
    "ch2|sample:ch2.nii.gz|--window 0,255"
    "lung1|sample:lung1_image.nrrd|--window -1000,1000 --ramp 100:0,130:1"
    "sphere64|phantom:sphere:64|--ramp 100:0,160:1 --gradient-ramp 0:1"
    "sphere64z3|phantom:sphere:64|--spacing 1,1,3 --ramp 100:0,160:1 --gradient-ramp 0:1"
    "shells64|phantom:shells:64|--ramp 60:0,90:1 --gradient-ramp 0:0,10:1"
    "ml64|ml:64|--window 0,255 --ramp 96:0,128:1,160:0 --gradient-ramp 0:1"
)
[ "$quick" = 1 ] && cases=("${cases[0]}" "${cases[4]}" "${cases[5]}")

printf '%-11s %7s %7s %-22s %s\n' volume median worst "worst view (az, el)" \
    "axis switch: max/median frame RMSE (shearwarp | raycast)"
for c in "${cases[@]}"; do
    IFS='|' read -r name vol opts <<<"$c"
    if [ "${vol#sample:}" != "$vol" ] &&
        ! vol=$(sh scripts/fetch-samples.sh --path "${vol#sample:}"); then
        printf '%-11s (not available, see the message above: skipped)\n' "$name"
        continue
    fi
    # shellcheck disable=SC2086
    v=$($B/swcheck validate $opts --views "$views" --size "$size" --threads "$threads" "$vol" |
        grep '^psnr')
    # shellcheck disable=SC2086
    r=$($B/swcheck rotate $opts --size "$size" --threads "$threads" "$vol" | grep '^rotate')
    med=$(awk '{print $5}' <<<"$v") worst=$(awk '{print $7}' <<<"$v")
    wv=$(awk '{printf "%s, %s", $10, $12}' <<<"$v")
    rs=$(awk '$2=="shearwarp"{printf "%s/%s=%s", $6, $10, $12}' <<<"$r")
    rr=$(awk '$2=="raycast"{printf "%s/%s=%s", $6, $10, $12}' <<<"$r")
    sw=$(awk '$2=="shearwarp"{print $4}' <<<"$r")
    printf '%-11s %7s %7s %-22s %s | %s (switch at %s deg)\n' "$name" "$med" "$worst" "$wv" \
        "$rs" "$rr" "$sw"
done
