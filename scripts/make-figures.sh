#!/bin/sh
# Regenerates the pictures in README.md (doc/img/) from the sample volumes
# with the built tool.  Needs ImageMagick's montage; lung1 comes from
# samples/ (fetched by scripts/fetch-samples.sh; the CT presets are left
# out with a message where it cannot be had).
set -eu
cd "$(dirname "$0")/.."
V=${VOXWARP:-build/voxwarp}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
mkdir -p doc/img
"$V" rotate tests/data/brainsmall.den --preset mri-head --frames 6 --quiet -o "$T/spin_%d.png"
montage "$T"/spin_[0-5].png -tile 6x1 -geometry +2+2 -background black doc/img/rotate.png
set --
if L=$(sh scripts/fetch-samples.sh --path lung1_image.nrrd); then
    for p in ct-skin ct-bone ct-skin-bone; do
        "$V" render "$L" --preset $p --size 256 -o "$T/$p.png"
        set -- "$@" "$T/$p.png"
    done
else
    echo "make-figures.sh: no lung1_image.nrrd (above): CT presets left out" >&2
fi
"$V" render tests/data/ch2.nii.gz --preset mri-head --azimuth -30 --size 256 -o "$T/mri-head.png"
"$V" render tests/data/1C3W_10.mrc --preset density-iso --zoom 2 --size 256 -o "$T/density-iso.png"
"$V" render tests/data/1C3W_10.mrc --preset density-shells --zoom 2 --size 256 -o "$T/density-shells.png"
montage -label '%t' "$@" "$T/mri-head.png" "$T/density-iso.png" "$T/density-shells.png" \
    -tile 6x1 -geometry 200x200+2+2 -pointsize 14 -background black -fill white doc/img/presets.png
# The same turn in both lighting modes: baked (the light turns with the head)
# over camera (the light stays upper left of the viewer)
for m in baked camera; do
    "$V" rotate tests/data/ch2.nii.gz --preset mri-head --lighting $m --frames 6 --size 160 --zoom 1.5 \
        --quiet -o "$T/light_${m}_%d.png"
done
python3 scripts/png-grid.py 6 doc/img/lighting.png "$T"/light_baked_[0-5].png \
    "$T"/light_camera_[0-5].png
echo "make-figures.sh: wrote doc/img/rotate.png doc/img/presets.png doc/img/lighting.png"
