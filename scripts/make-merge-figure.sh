#!/bin/sh
# Makes doc/img/merge.png, the picture of README's "Merged visualizations":
# left, an isodose-like field (nested shells made with `voxwarp phantom`)
# over the MRI head ch2.nii.gz; right, the ball and stick of
# tests/data/model/1orc.pdb inside the density map computed from it.  From
# repository data only; needs python3 (no ImageMagick: the two renders are
# put side by side by scripts/png-row.py).
set -eu
cd "$(dirname "$0")/.."
V=${VOXWARP:-build/voxwarp}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
mkdir -p doc/img
"$V" phantom shells --size 61 -o "$T/dose.nrrd"
"$V" render tests/data/ch2.nii.gz --preset mri-head --overlay "$T/dose.nrrd" \
    --overlay-window 0,1 --overlay-origin 5,-96,34 --overlay-iso 0.3w:0.3:1:yellow \
    --overlay-iso 0.62w:0.6:1:orange --overlay-iso 0.95w:0.95:1:red --azimuth -30 \
    --size 256 -o "$T/a.png"
"$V" render tests/data/model/1orc_map.ccp4 --supersample 2,2,2 --crop 24:48,24:48,24:48 \
    --crop-reframe --iso 0.6:0.2:1:cyan --color rgb --atoms tests/data/model/1orc.pdb --atom-radius 0.3 \
    --bond-radius 0.12 --zoom 1.3 --elevation 20 --azimuth 30 --size 256 -o "$T/b.png"
python3 scripts/png-row.py "$T/a.png" "$T/b.png" doc/img/merge.png
echo "make-merge-figure.sh: wrote doc/img/merge.png"
