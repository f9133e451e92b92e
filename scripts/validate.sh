#!/usr/bin/env bash
# validate.sh - how close shear-warp's images are to the truth, on real
# volumes and phantoms, in two parts:
#
# 1. Agreement with the ray caster (--only agree): PSNR of shear-warp
#    against the ray caster sampling at the sheared slice spacing, over 64
#    view directions spread over the sphere (median, worst, worst view),
#    and a rotation through the principal-axis switch (11 frames 1 degree
#    apart around it: 40..50 degrees of azimuth for cubic voxels; the
#    largest frame-to-frame RMSE against the median, for both renderers).
#    Both renderers use the same classified volume (8-bit window, opacity =
#    value ramp x gradient ramp, diffuse shading), the same camera and the
#    same thresholds (0.95 early termination, 0.05 minimum opacity).
#    Shear-warp uses its default (automatic) supersampling: lung1 (5 mm
#    slices) and sphere64z3 (voxels 3 units tall) are supersampled, the
#    rest not.  Goal: median >= 35 dB and worst >= 30 dB per volume.
#
# 2. Against a converged reference (--only reference): each volume
#    classified by `voxwarp prep` with its preset (density maps:
#    density-iso; MRI: mri-head; CT: ct-skin-bone; the density maps are
#    1C3W_10, EMD-3001 and the map computed from the atomic model 1orc at
#    0.5 A per voxel, tests/data/model; 5i55_tiny, 6 x 8 x 10 voxels, is
#    too small to say anything), and over the same 64 views (a) shear-warp
#    and (b) the ray caster, both at their defaults (automatic
#    supersampling; step 1, one ray per pixel; thresholds 1 and 0, black
#    background, as `voxwarp render`), each against a converged
#    reference, the ray caster at step 0.25 with 4 x 4 rays per pixel;
#    (c) shear-warp against (b); (d) the ray caster at shear-warp's sample
#    spacing along the ray (L / L0: 1 to 1.73 for cubic voxels) against
#    the reference, what that sampling alone costs; (e) shear-warp with
#    2 x 2 supersampling forced against the reference, what the in-slice
#    resampling costs; (a) runs with the automatic intermediate slices
#    (--slices auto; off is the default) and (f) without them (the
#    default; gap off = (f) - (b)), what they gain.  gap = (a) - (b) per
#    view: how much further from the converged image shear-warp is than
#    the ray caster (negative: further).  Goals: gap median >= -1 dB and worst >= -2 dB
#    per volume; (c) median >= 35 dB and worst >= 30 dB.  Two density maps
#    are also rendered at half the reference's step and with twice its
#    rays on 8 views, to show that the reference has converged.
#
#   bash scripts/validate.sh [--views N] [--size N] [--threads N] [--quick]
#                            [--only agree|reference] [--out DIR]
#
# --size: part 1's image size (256); part 2 renders 160 x 160 (the size the
# fidelity measurements on density maps used) unless --size is given.
# --quick: a few volumes of each part, 16 views in part 2 (CI size: a
# minute or two).  --out: where part 2 keeps its per-view output, one file per
# volume (default build-nooiio/validate).  Builds build-nooiio/ (the C core
# only, so a plain cc links it: libvoxwarp.a, voxwarp) and
# build-nooiio/swcheck (scripts/swcheck.c).  lung1 is used when
# scripts/fetch-samples.sh has fetched it into samples/ (or $VW_SAMPLES),
# and skipped with a note otherwise.  The whole script takes about 15
# minutes on 2 otherwise idle cores, half of it lung1's reference (the
# converged reference is 16 rays per pixel at 4x the samples: about 60
# times a default ray-cast frame).
set -euo pipefail
cd "$(dirname "$0")/.."
views=64 size= threads=0 quick=0 only= out=
while [ $# -gt 0 ]; do
    case "$1" in
        --views) views=$2; shift 2 ;;
        --size) size=$2; shift 2 ;;
        --threads) threads=$2; shift 2 ;;
        --quick) quick=1; shift ;;
        --only) only=$2; shift 2 ;;
        --out) out=$2; shift 2 ;;
        *) echo "usage: $0 [--views N] [--size N] [--threads N] [--quick]" \
                "[--only agree|reference] [--out DIR]" >&2; exit 2 ;;
    esac
done
case "$only" in ""|agree|reference) ;; *) echo "$0: --only agree or reference" >&2; exit 2 ;; esac
B=build-nooiio
out=${out:-$B/validate}
make -s -j2 OIIO=0 $B/libvoxwarp.a $B/voxwarp
# the libraries the build linked with (libpng, zlib, libdeflate when found)
LIBS=$(sed -n 's/.* LDLIBS=\(.*\) OIIO_CFLAGS=.*/\1/p' $B/config)
# shellcheck disable=SC2086
cc -std=c11 -O2 -Wall -Wextra -D_DEFAULT_SOURCE -Iinclude -Isrc -o $B/swcheck scripts/swcheck.c \
    $B/libvoxwarp.a ${LIBS:--lpng -lz -lm -pthread}

# The path of a volume: tests/data/NAME, or samples/NAME when fetched
# (never downloaded here); fails with a note otherwise.
sample() {
    local d=${VW_SAMPLES:-samples}
    if [ -f "tests/data/$1" ]; then echo "tests/data/$1"
    elif [ -f "$d/$1" ]; then echo "$d/$1"
    else echo "$1: not in tests/data or $d (sh scripts/fetch-samples.sh fetches it)" >&2
        return 1
    fi
}

# ---- part 1 ----------------------------------------------------------------
# name | volume (sample:NAME is sample NAME above) | options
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

if [ "$only" != reference ]; then
printf '%-11s %7s %7s %-22s %s\n' volume median worst "worst view (az, el)" \
    "axis switch: max/median frame RMSE (shearwarp | raycast)"
for c in "${cases[@]}"; do
    IFS='|' read -r name vol opts <<<"$c"
    if [ "${vol#sample:}" != "$vol" ] && ! vol=$(sample "${vol#sample:}"); then
        printf '%-11s (not available, see the message above: skipped)\n' "$name"
        continue
    fi
    # shellcheck disable=SC2086
    v=$($B/swcheck validate $opts --views "$views" --size "${size:-256}" --threads "$threads" \
        "$vol" | grep '^psnr')
    # shellcheck disable=SC2086
    r=$($B/swcheck rotate $opts --size "${size:-256}" --threads "$threads" "$vol" |
        grep '^rotate')
    med=$(awk '{print $5}' <<<"$v") worst=$(awk '{print $7}' <<<"$v")
    wv=$(awk '{printf "%s, %s", $10, $12}' <<<"$v")
    rs=$(awk '$2=="shearwarp"{printf "%s/%s=%s", $6, $10, $12}' <<<"$r")
    rr=$(awk '$2=="raycast"{printf "%s/%s=%s", $6, $10, $12}' <<<"$r")
    sw=$(awk '$2=="shearwarp"{print $4}' <<<"$r")
    printf '%-11s %7s %7s %-22s %s | %s (switch at %s deg)\n' "$name" "$med" "$worst" "$wv" \
        "$rs" "$rr" "$sw"
done
fi

# ---- part 2 ----------------------------------------------------------------
[ "$only" = agree ] && exit 0
# name | volume file (tests/data or samples) | voxwarp prep options
refs=(
    "1C3W_10|1C3W_10.mrc|--preset density-iso"
    "EMD-3001|EMD-3001.map|--preset density-iso"
    "1orc-model|model/1orc_map.ccp4|--preset density-iso"
    "brainsmall|brainsmall.den|--preset mri-head --spacing 1,1,1.3"
    "ch2|ch2.nii.gz|--preset mri-head"
    "lung1|lung1_image.nrrd|--preset ct-skin-bone"
)
rviews=$views check_views=8 checks="1C3W_10 1orc-model"
if [ "$quick" = 1 ]; then
    refs=("${refs[0]}" "${refs[1]}")
    rviews=16 check_views=2 checks=1C3W_10
fi
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo
echo "Against the converged reference (ray caster, step 0.25, 4 x 4 rays per pixel):" \
    "$rviews views, ${size:-160} x ${size:-160}, PSNR in dB, median / worst;" \
    "gap = (a) - (b), worst view in brackets (azimuth, elevation)"
printf '%-11s %-13s %-13s %-13s %-28s %-13s %-13s %-13s %-13s %s\n' volume "(a) sw-ref" \
    "(b) rc-ref" "(c) sw-rc" "gap (a)-(b) [worst view]" "(d) rcL-ref" "(e) sw2-ref" \
    "(f) swoff-ref" "gap off" "ms per frame sw / sw off / rc / ref"
for c in "${refs[@]}"; do
    IFS='|' read -r name file opts <<<"$c"
    if ! vol=$(sample "$file"); then
        printf '%-11s (not available, see the message above: skipped)\n' "$name"
        continue
    fi
    # shellcheck disable=SC2086
    $B/voxwarp prep "$vol" $opts --threads "$threads" -o "$tmp/$name.vwc" >/dev/null 2>&1 ||
        { echo "$0: voxwarp prep $vol $opts failed" >&2; exit 1; }
    $B/swcheck reference --views "$rviews" --size "${size:-160}" --threads "$threads" \
        --slices 0 "$tmp/$name.vwc" >"$out/$name.txt"
    awk -v name="$name" '$1 == "summary" {
        gap = sprintf("%5.2f / %5.2f [%s, %s]", $14, $15, $17, $18)
        printf "%-11s %5.2f / %5.2f %5.2f / %5.2f %5.2f / %5.2f %-28s %5.2f / %5.2f %5.2f / %5.2f",
            name, $5, $6, $8, $9, $11, $12, gap, $27, $28, $30, $31
        printf " %5.2f / %5.2f %5.2f / %5.2f", $42, $43, $45, $46
        printf " %s / %s / %s / %s\n", $23, $48, $24, $25 }' "$out/$name.txt"
done
echo
echo "gap by shear-warp's sample spacing along the ray, L / L0, [bin):views:median:worst of the" \
    "gap:median of (d) - (b), what sampling at L costs the ray caster:median:worst of the gap" \
    "without intermediate slices"
for c in "${refs[@]}"; do
    IFS='|' read -r name file opts <<<"$c"
    [ -f "$out/$name.txt" ] || continue
    printf '%-11s %s\n' "$name" "$(grep '^gap_by_spacing' "$out/$name.txt" | cut -d' ' -f2-)"
done
# the reference converged: half its step, twice its rays (the density
# maps, whose thin isosurfaces converge slowest)
echo
echo "The reference against itself at half the step / with 8 x 8 rays per pixel," \
    "$check_views views (median / worst dB):"
for name in $checks; do
    [ -f "$tmp/$name.vwc" ] || continue
    $B/swcheck reference --views "$check_views" --size "${size:-160}" --threads "$threads" \
        --check-ref "$tmp/$name.vwc" >"$out/$name-converged.txt"
    awk -v name="$name" '$1 == "converged" {
        printf "%-11s step 0.125: %s / %s   8 x 8 rays: %s / %s\n", name, $5, $6, $8, $9 }' \
        "$out/$name-converged.txt"
done
