#!/bin/sh
# Regenerates the projection-mode and antialiasing pictures of README.md
# (doc/img/mode-*.png, doc/img/antialias-*.png) from tests/data and
# `voxwarp phantom` with the built tool.
set -eu
cd "$(dirname "$0")/.."
V=${VOXWARP:-build/voxwarp}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
mkdir -p doc/img
# MIP of the density map: the seven helices, inferno
"$V" render tests/data/1C3W_10.mrc --mode mip --colormap inferno --window 0%,100% --zoom 1.6 \
    --azimuth 30 --elevation 20 --size 200 -o doc/img/mode-mip.png
# MinIP of the MRI inside the head (cropped so that the air around it does
# not win every ray): the ventricles, the darkest tissue
"$V" render tests/data/ch2.nii.gz --mode minip --crop 40:141,50:170,50:130 --window 20%,99.9% \
    --zoom 1.5 --size 200 -o doc/img/mode-minip.png
# average: an X-ray-like side view of the MRI
"$V" render tests/data/ch2.nii.gz --mode average --window 0%,85% --zoom 1.3 --azimuth 90 \
    --size 200 -o doc/img/mode-average.png
# antialiasing: the Marschner-Lobb isosurface, minified, without and with 3 x 3
"$V" phantom ml --size 128 -o "$T/ml.nrrd" >/dev/null
for n in 1 3; do
    "$V" render "$T/ml.nrrd" --iso 0.5:1:1 --azimuth 20 --elevation 30 --size 120 \
        --antialias $n -o doc/img/antialias-$n.png
done
echo "make-mode-figures.sh: wrote doc/img/mode-{mip,minip,average}.png doc/img/antialias-{1,3}.png"
