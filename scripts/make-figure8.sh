#!/bin/sh
# Makes doc/img/figure8.png, the picture of README's "Cut-aways and
# combined classifications": the seed paper's figure 8, one image from two
# classifications of one CT already computed (two .vwc caches, ct-skin and
# ct-bone), the skin on one half and the bone on the other, turning (four
# frames of a rotation).  The CT is samples/lung1_image.nrrd when
# scripts/fetch-samples.sh has fetched it ($VW_SAMPLES for another folder);
# without it the shells phantom stands in (outer shell on one half, inner
# ones on the other).  Repository data only; needs python3.
set -eu
cd "$(dirname "$0")/.."
V=${VOXWARP:-build/voxwarp}
S=${VW_SAMPLES:-samples}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
mkdir -p doc/img
if [ -f "$S/lung1_image.nrrd" ]; then
    # the chest's middle, every slice: skin and ribs, turning about +z
    in="$S/lung1_image.nrrd"
    "$V" prep "$in" --crop 60:452,100:420,: --crop-reframe --preset ct-skin --color rgb -o "$T/skin.vwc"
    "$V" prep "$in" --crop 60:452,100:420,: --crop-reframe --preset ct-bone -o "$T/bone.vwc"
    view="--elevation 15 --zoom 1.2"
else
    "$V" phantom shells --size 96 -o "$T/shells.nrrd"
    "$V" prep "$T/shells.nrrd" --color rgb --iso 0.2w:0.9:1:#f0c8a0 -o "$T/skin.vwc"
    "$V" prep "$T/shells.nrrd" --color rgb --iso 0.5w:0.9:1:#fff0d0 --iso 0.85w:1:1:red \
        -o "$T/bone.vwc"
    view="--elevation 20"
fi
# the plane x = center: skin on -x, bone on +x, fixed to the volume
"$V" rotate "$T/skin.vwc" --part "$T/bone.vwc" --part-region half:1,0,0 $view \
    --from 20 --frames 4 --size 180 -o "$T/f%d.png"
python3 scripts/png-row.py "$T/f0.png" "$T/f1.png" "$T/f2.png" "$T/f3.png" doc/img/figure8.png
echo "make-figure8.sh: wrote doc/img/figure8.png"
