#!/bin/sh
# Regenerates the perspective picture of README.md (doc/img/perspective.png)
# from tests/data with the built tool: the same view of the ch2 MRI head
# orthographic (left) and in perspective with a 70-degree field of view
# (middle: shear-warp; right: the ray caster), side by side.
set -eu
cd "$(dirname "$0")/.."
V=${VOXWARP:-build/voxwarp}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
mkdir -p doc/img
"$V" prep tests/data/ch2.nii.gz --preset mri-head --color rgb -o "$T/head.vwc" >/dev/null
view="--azimuth 40 --elevation 10 --zoom 1.3 --size 200"
# shellcheck disable=SC2086
"$V" render "$T/head.vwc" $view -o "$T/ortho.png"
# shellcheck disable=SC2086
"$V" render "$T/head.vwc" $view --perspective 70 -o "$T/persp.png"
# shellcheck disable=SC2086
"$V" render "$T/head.vwc" $view --perspective 70 --renderer raycast -o "$T/persp-rc.png"
python3 scripts/png-row.py "$T/ortho.png" "$T/persp.png" "$T/persp-rc.png" doc/img/perspective.png
echo "make-persp-figure.sh: wrote doc/img/perspective.png"
