#!/bin/sh
# Regenerates doc/img/transparent.png of README.md: a frame rendered with
# --background transparent (RGBA, straight alpha) composited over a
# checkerboard with the usual "over" (c a + (1 - a) b, scripts/png-row.py),
# so that the semi-transparent parts show.  From tests/data with the built
# tool; python3 only (no ImageMagick).
set -eu
cd "$(dirname "$0")/.."
V=${VOXWARP:-build/voxwarp}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
mkdir -p doc/img
# the MRI head (opaque skin, soft edges) and the density map's nested
# semi-transparent shells, in color
"$V" render tests/data/ch2.nii.gz --preset mri-head --azimuth 40 --elevation 15 --zoom 0.85 \
    --size 200 --background transparent -o "$T/head.png"
"$V" render tests/data/1C3W_10.mrc --preset density-shells --color rgb --azimuth 30 \
    --elevation 20 --zoom 1.4 --size 200 --background transparent -o "$T/shells.png"
python3 scripts/png-row.py "$T/head.png" "$T/shells.png" doc/img/transparent.png
echo "make-transparent-figure.sh: wrote doc/img/transparent.png"
